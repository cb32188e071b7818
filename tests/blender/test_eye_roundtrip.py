"""The avatar blinks when its input blinks: the default avatar's own eyeBlink units rendered as a video, baked
by the product's bake onto a new default avatar (bench/eye_roundtrip.py measures the same with more blinks)."""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

from eye_roundtrip import blink_schedule, bake_blinks, compare_blinks, render_blink_video  # noqa: E402

#: a blink of both eyes, a fast one, then a wink of each eye, open in between
BLINKS = ((6, 2, 2, 2, ("left", "right")), (18, 1, 1, 1, ("left", "right")),
          (28, 2, 3, 2, ("left",)), (42, 2, 3, 2, ("right",)))


def test_the_avatar_blinks_with_its_input_and_only_then(ext, tmp_path):
    schedule = blink_schedule(56, BLINKS)
    video = render_blink_video(tmp_path / "blinks.mp4", "workbench", 256, schedule)
    baked = bake_blinks(video)
    for eye in ("left", "right"):
        result = compare_blinks(schedule[eye], baked[eye])
        assert result["closures"] == 3 and result["missed"] == 0, (eye, result)
        assert max(result["onset"]) <= 2 and max(result["release"]) <= 2, (eye, result)
        assert result["false_closed"] == 0, (eye, result)
        assert baked[eye][schedule[eye] == 0].mean() < 0.15          # open eyes stay open, not half shut
    # each wink closes its own side only
    wink_left = slice(29, 33)
    assert baked["left"][wink_left].min() >= 0.5 and baked["right"][wink_left].max() < 0.5
    assert np.isfinite(baked["left"]).all()
