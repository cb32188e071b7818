"""Recording a displacement set from real footage, and using it instead of the default."""

import subprocess
import sys

import numpy as np
import pytest

from emotional_avatar.animation.defaults import expression_library
from emotional_avatar.animation.displacements import load_sets, to_avatar
from emotional_avatar.animation.recording import record_expression
from emotional_avatar.capture import open_source
from emotional_avatar.errors import AvatarError
from emotional_avatar.handles.layout import HANDLE_LANDMARKS
from testdata import ROOT, shared

SMILE = ("video", "smile_neutral_640x360.mp4")
HANDLE = {landmark: k for k, landmark in enumerate(HANDLE_LANDMARKS)}


def test_recorded_smile_lifts_the_mouth_corners_on_the_avatar():
    recorded, report = record_expression(open_source(str(shared(*SMILE))), "happy", 0.0, 1.6)
    assert report["frames"] > 40 and 0.8 < report["peak_time"] <= 1.6
    assert np.allclose(recorded.frames[0], 0) and len(recorded.frames) == 11
    on_avatar = to_avatar(recorded, expression_library().details_neutral).peak
    right, left = on_avatar[HANDLE[61]], on_avatar[HANDLE[291]]
    assert right[1] > 0.03 and left[1] > 0.03                    # up, in the avatar's frame (+y)
    assert right[0] < 0 < left[0]                                # and outwards (wider mouth)


def test_a_still_clip_is_refused():
    with pytest.raises(AvatarError, match="hardly moves"):
        record_expression(open_source(str(shared(*SMILE))), "happy", 0.0, 0.4)   # the neutral start only


def test_record_cli_adds_to_a_file_and_set_up_uses_it(tmp_path):
    out = tmp_path / "mine.json"
    cmd = [sys.executable, "-m", "emotional_avatar", "record", "--expression", "happy",
           "--video", str(shared(*SMILE)), "--end", "1.6", "--out", str(out)]
    result = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    sets, _ = load_sets(out)
    assert list(sets) == ["happy"] and "recorded from" in sets["happy"].source
    library = expression_library(out)                          # recorded happy, defaults for the rest
    assert library.sets["happy"].source == sets["happy"].source
    assert library.sets["sad"].source.startswith("authored")
