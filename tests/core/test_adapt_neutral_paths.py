"""The neutral adaptation on the paths that use it (issue 19, part 4): each analyzed frame says how many frames
have adapted the neutral (what the Live panel shows), and ``bake --adapt-neutral`` reaches the bake."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from testdata import shared
from trackdata import SMILE, landmarks


def _shifted_calibration():
    """The man's calibration (neutral 0-16, happy 20-67), its neutral's inner brows 1.5% of the eye span lower."""
    from emotional_avatar.expression.calibration import calibrate
    from emotional_avatar.expression.features import make_neutral
    from emotional_avatar.landmarks import indices as ix

    marks = landmarks(SMILE)
    takes = {"neutral": np.arange(17) * 2 // 17, "happy": np.arange(48) * 2 // 48}
    classifier = calibrate({"neutral": marks[0:17], "happy": marks[20:68]}, takes=takes)[0]
    truth = classifier.neutral
    moved = truth.landmarks.copy()
    span = np.linalg.norm(moved[ix.RIGHT_EYE_OUTER] - moved[ix.LEFT_EYE_OUTER])
    for i in (ix.RIGHT_BROW_INNER, ix.LEFT_BROW_INNER):
        moved[i, 1] += 0.015 * span
    classifier.neutral = make_neutral(moved)
    return classifier, truth


@pytest.mark.parametrize("adapt", [True, False], ids=["on", "off"])
def test_every_frame_carries_the_count_of_frames_that_adapted_the_neutral(adapt):
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer

    classifier, truth = _shifted_calibration()
    shifted = classifier.neutral
    analyzer = ExpressionAnalyzer(classifier=classifier, visibility=False, adapt_neutral=adapt)
    results = [analyzer.analyze(f.rgb, f.time, f.index) for f in VideoSource(shared("video", SMILE))]
    counts = [r.adapted for r in results]
    if not adapt:
        assert set(counts) == {None} and analyzer.neutral is shifted
        return
    assert counts == sorted(counts) and counts[-1] == analyzer.adaptation.frames
    # the neutral stretches (0-16, 70-71) adapt it, the smile (20-67) does not
    assert counts[16] >= 12 and counts[67] - counts[20] <= 2, counts
    distance = lambda n: np.abs(n.measures - truth.measures).max() / truth.size     # noqa: E731
    assert distance(analyzer.neutral) < 0.9 * distance(shifted)


def test_bake_cli_passes_adapt_neutral_and_refuses_it_without_a_calibration(tmp_path, monkeypatch, capsys):
    from emotional_avatar.cli import main
    from emotional_avatar.cli import blender_layer

    calls = []

    def run_bake(*args, **kw):
        calls.append(kw)
        return SimpleNamespace()

    monkeypatch.setattr(blender_layer, "blender_jobs", lambda: SimpleNamespace(run_bake=run_bake))
    video, out = str(shared("video", SMILE)), str(tmp_path / "baked.blend")
    assert main(["bake", "--video", video, "--out", out, "--adapt-neutral"]) == 2
    assert "--adapt-neutral adapts a calibration's neutral" in capsys.readouterr().err and not calls
    calibration = tmp_path / "me.json"
    calibration.write_text("{}")                  # the stand-in bake never reads it
    for flag in ([], ["--adapt-neutral"]):
        assert main(["bake", "--video", video, "--out", out, "--calibration", str(calibration), "--verbose",
                     *flag]) == 0
    assert [c["adapt_neutral"] for c in calls] == [False, True]
