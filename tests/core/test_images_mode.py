"""Photos are analyzed one by one (issue 19): a fresh detection each, no tracking, no filter, no smoothing."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from testdata import shared
from emotional_avatar.cli import main
from trackdata import SMILE

PHOTOS = [("muxspace", "images", "Aaron_Eckhart_0001.jpg"), ("faceapi", "happy.jpg"), ("faceapi", "surprised.jpg"),
          ("faceapi", "angry.jpg"), ("pyfeat", "happy.jpg")]


def _photo(parts):
    return shared("faces", "labelled", *parts)


def _analyze(tmp_path, name, *inputs, extra=()):
    out = tmp_path / f"{name}.json"
    assert main(["analyze", "--video", *map(str, inputs), "--out", str(out), *extra]) == 0
    return json.loads(out.read_text())


def test_a_folder_of_photos_gives_each_photo_its_own_result(tmp_path):
    folder = tmp_path / "photos"
    folder.mkdir()
    for k, parts in enumerate(PHOTOS):
        shutil.copy(_photo(parts), folder / f"{k}_{parts[-1]}")
    together = _analyze(tmp_path, "folder", folder, extra=["--smooth"])
    assert together["mode"] == "stills" and len(together["frames"]) == len(PHOTOS)
    for k, frame in enumerate(together["frames"]):
        alone = _analyze(tmp_path, f"alone{k}", folder / frame["image"])["frames"][0]
        # the same numbers as the photo analyzed on its own: nothing leaks from the photos before it
        assert np.allclose(frame["landmarks"], alone["landmarks"], atol=1e-3)
        assert frame["probabilities"] == alone["probabilities"]
        # the label is the photo's own, not a filtered one
        assert frame["label"] == frame["raw_label"] == max(frame["probabilities"], key=frame["probabilities"].get)
        assert frame["filtered"] == frame["probabilities"]
    assert {f["raw_label"] for f in together["frames"]} >= {"happy", "surprised"}


def test_several_photo_inputs_are_stills_and_a_video_is_a_sequence(tmp_path):
    doc = _analyze(tmp_path, "list", _photo(PHOTOS[1]), _photo(PHOTOS[2]))
    assert doc["mode"] == "stills" and [f["image"] for f in doc["frames"]] == ["happy.jpg", "surprised.jpg"]
    video = _analyze(tmp_path, "video", shared("video", SMILE), extra=["--max-frames", "20"])
    assert video["mode"] == "video"
    # a video is filtered: the first frames' filtered probabilities differ from the raw ones
    assert any(f["filtered"] != f["probabilities"] for f in video["frames"] if f["face_found"])


def test_a_video_among_several_inputs_is_refused(tmp_path, capsys):
    out = tmp_path / "r.json"
    assert main(["analyze", "--video", str(_photo(PHOTOS[1])), str(shared("video", SMILE)), "--out", str(out)]) == 2
    assert "not an image" in capsys.readouterr().err and not out.exists()


def test_the_analyzer_in_stills_mode_keeps_no_state():
    from emotional_avatar.capture.images import read_rgb
    from emotional_avatar.expression.analyzer import ExpressionAnalyzer

    analyzer = ExpressionAnalyzer(stills=True)
    happy, surprised = read_rgb(_photo(PHOTOS[1])), read_rgb(_photo(PHOTOS[2]))
    first = analyzer.analyze(surprised)
    analyzer.analyze(happy)
    again = analyzer.analyze(surprised)
    assert analyzer.mode == "stills"
    assert np.array_equal(first.probabilities, again.probabilities) and first.label == again.label
    assert np.array_equal(first.filtered, first.probabilities)


@pytest.mark.parametrize("bad", [[], ["/no/such/photo.jpg"]])
def test_an_empty_or_missing_photo_list_is_an_input_error(bad):
    from emotional_avatar.capture.images import image_files
    from emotional_avatar.errors import InvalidInputError

    with pytest.raises(InvalidInputError):
        image_files(bad)


def test_analyze_adapts_the_neutral_of_a_video_on_request(tmp_path):
    from emotional_avatar.expression.calibration import calibrate
    from emotional_avatar.expression.persist import save
    from trackdata import landmarks

    marks = landmarks(SMILE)
    classifier, _ = calibrate({"neutral": marks[0:16], "happy": marks[22:66]},
                              takes={"neutral": np.repeat([0, 1], 8), "happy": np.repeat([0, 1], 22)})
    save(classifier, tmp_path / "me.json")
    doc = _analyze(tmp_path, "adapted", shared("video", SMILE),
                   extra=["--calibration", str(tmp_path / "me.json"), "--adapt-neutral"])
    plain = _analyze(tmp_path, "plain", shared("video", SMILE), extra=["--calibration", str(tmp_path / "me.json")])
    assert doc["mode"] == "video" and doc["classifier"] == "user_svc"
    # frames after the first neutral ones are measured against the adapted neutral: their features move
    moved = [abs(a["features"]["brow_gap"] - b["features"]["brow_gap"])
             for a, b in zip(doc["frames"][10:16], plain["frames"][10:16])]
    assert max(moved) > 0 and [f["raw_label"] for f in doc["frames"][:16]] == ["neutral"] * 16
