"""``network_every``: a tracked sequence reads the expression network on one frame in N and reuses it between;
photos and a face found again always get a fresh reading."""

from __future__ import annotations

import json

import numpy as np
import pytest

from testdata import shared
from trackdata import SMILE
from emotional_avatar.capture import VideoSource


class CountingModel:
    """The real AppearanceModel, counting its forward passes."""

    def __init__(self):
        from emotional_avatar.appearance import AppearanceModel

        self.model, self.calls = AppearanceModel(), 0

    def read(self, rgb, landmarks):
        self.calls += 1
        return self.model.read(rgb, landmarks)


def _frames(n):
    video = VideoSource(shared("video", SMILE))
    try:
        return [frame.rgb for _, frame in zip(range(n), video)]
    finally:
        video.release()


def _run(frames, every, stills=False):
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer

    model = CountingModel()
    analyzer = ExpressionAnalyzer(appearance=model, network_every=every, stills=stills)
    return [analyzer.analyze(rgb, index=i) for i, rgb in enumerate(frames)], model.calls, analyzer


def test_every_second_frame_reads_the_network_and_the_frame_between_reuses_it():
    frames = _frames(12)
    every, calls, _ = _run(frames, 1)
    halved, half_calls, _ = _run(frames, 2)
    assert calls == 12 and half_calls == 6
    for i in range(0, 12, 2):
        # a fresh reading is the network's own on that frame; the next frame carries it unchanged
        assert np.array_equal(halved[i].appearance, every[i].appearance)
        assert np.array_equal(halved[i + 1].appearance, halved[i].appearance)
        # the landmarks and features are still this frame's own
        assert np.array_equal(halved[i + 1].features, every[i + 1].features)
    assert not np.array_equal(every[1].appearance, every[0].appearance), "the network reads each frame anew"


def test_a_face_found_again_gets_a_fresh_reading():
    frames = _frames(4)
    blank = np.zeros_like(frames[0])
    results, calls, _ = _run([frames[0], blank, frames[1], frames[2]], 3)
    assert not results[1].face_found
    # frame 0 reads, frame 1 has no face, frame 2 reads afresh although 3 frames have not passed, 3 reuses
    assert calls == 2 and np.array_equal(results[3].appearance, results[2].appearance)


def test_photos_always_read_the_network():
    frames = _frames(3)
    _, calls, analyzer = _run(frames, 5, stills=True)
    assert calls == 3 and analyzer.mode == "stills"


@pytest.mark.parametrize("bad", [0, -1, 1.5])
def test_network_every_must_be_a_whole_number_of_frames(bad):
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer

    with pytest.raises(ValueError, match="network_every"):
        ExpressionAnalyzer(network_every=bad)


def test_analyze_takes_network_every_and_says_so(tmp_path, capsys):
    from emotional_avatar.cli import main
    from emotional_avatar.errors import InvalidInputError

    out = tmp_path / "fast.json"
    assert main(["analyze", "--video", str(shared("video", SMILE)), "--max-frames", "6", "--one-crop",
                 "--network-every", "2", "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["network_every"] == 2 and doc["mode"] == "video"
    with pytest.raises(InvalidInputError, match="--network-every"):
        from emotional_avatar.cli.analyze import check
        import argparse
        from emotional_avatar.cli import analyze

        parser = argparse.ArgumentParser()
        analyze.add_arguments(parser)
        check(parser.parse_args(["--video", str(shared("video", SMILE)), "--out", str(tmp_path / "x.json"),
                                 "--network-every", "0"]))
