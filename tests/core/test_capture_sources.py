"""Frame sources on real files: videos, image folders, broken inputs, a camera that is not there."""

from __future__ import annotations

import shutil
import time

import numpy as np
import pytest

from emotional_avatar.capture import ImageFolderSource, LatestFrameCapture, VideoSource, open_source
from emotional_avatar.capture.camera import CameraSource, backend_order
from emotional_avatar.errors import InvalidInputError
from testdata import shared


def test_video_yields_every_frame_in_order_with_times():
    frames = list(VideoSource(shared("video", "smile_neutral_640x360.mp4")))
    assert len(frames) == 72
    assert frames[0].rgb.shape == (360, 640, 3) and frames[0].rgb.dtype == np.uint8
    assert [f.index for f in frames] == list(range(72))
    assert frames[30].time == pytest.approx(1.0)


def test_truncated_video_is_a_clear_error(tmp_path):
    data = shared("video", "smile_neutral_640x360.mp4").read_bytes()
    broken = tmp_path / "truncated.mp4"
    broken.write_bytes(data[: len(data) // 2])
    start = time.monotonic()
    with pytest.raises(InvalidInputError, match="truncated"):
        VideoSource(broken)
    assert time.monotonic() - start < 5


def test_missing_video_and_non_video_file(tmp_path):
    with pytest.raises(InvalidInputError, match="not found"):
        VideoSource(tmp_path / "nope.mp4")
    text = tmp_path / "notes.mp4"
    text.write_text("not a video at all")
    with pytest.raises(InvalidInputError):
        VideoSource(text)


def test_missing_camera_fails_fast():
    start = time.monotonic()
    with pytest.raises(InvalidInputError, match="camera 97"):
        CameraSource(97)
    assert time.monotonic() - start < 10


def test_backend_order_per_platform():
    assert backend_order("linux") == ["CAP_V4L2", "CAP_ANY"]
    assert backend_order("darwin") == ["CAP_AVFOUNDATION", "CAP_ANY"]
    assert backend_order("win32") == ["CAP_MSMF", "CAP_DSHOW", "CAP_ANY"]
    assert backend_order("sunos5") == ["CAP_ANY"]


def test_image_folder_in_name_order_and_grey_images(tmp_path):
    folder = shared("faces", "labelled", "faceapi")
    for name in ("happy.jpg", "angry.jpg"):
        shutil.copy(folder / name, tmp_path / name)
    shutil.copy(shared("faces", "labelled", "muxspace", "images", "Aaron_Eckhart_0001.jpg"), tmp_path / "grey.jpg")
    frames = list(ImageFolderSource(tmp_path))
    assert [f.name for f in frames] == ["angry.jpg", "grey.jpg", "happy.jpg"]
    assert all(f.rgb.ndim == 3 and f.rgb.shape[2] == 3 for f in frames)


def test_open_source_dispatch(tmp_path):
    assert isinstance(open_source(str(shared("video", "smile_neutral_640x360.mp4"))), VideoSource)
    assert isinstance(open_source(shared("faces", "unlabelled", "astronaut.png")), ImageFolderSource)
    with pytest.raises(InvalidInputError, match="not found"):
        open_source(tmp_path / "missing.mov")
    with pytest.raises(InvalidInputError, match="no images"):
        open_source(tmp_path)


def test_threaded_capture_hands_over_only_the_latest_frame():
    source = VideoSource(shared("video", "sad_to_happy_640x360.mp4"))
    seen = []
    with LatestFrameCapture(source) as capture:
        while (frame := capture.latest(timeout=5)) is not None:
            seen.append(frame.index)
            time.sleep(0.02)           # a slow consumer: the capture thread must drop frames, not queue them
    assert seen == sorted(set(seen))
    assert len(seen) < 472             # frames were dropped rather than queued
    assert source.capture is None      # released at the end


def test_threaded_capture_releases_and_reraises_on_error(tmp_path):
    shutil.copy(shared("faces", "unlabelled", "astronaut.png"), tmp_path / "a.png")
    (tmp_path / "b.png").write_bytes(b"\x89PNG broken")
    source = ImageFolderSource(tmp_path)
    capture = LatestFrameCapture(source).start()
    with pytest.raises(InvalidInputError, match="b.png"):
        for _ in range(3):
            capture.latest(timeout=5)
    capture.stop()
    assert not capture._thread.is_alive()


def test_threaded_capture_stop_releases_the_source():
    source = VideoSource(shared("video", "sad_to_happy_640x360.mp4"))
    capture = LatestFrameCapture(source).start()
    assert capture.latest(timeout=5) is not None
    capture.stop()
    assert source.capture is None and not capture._thread.is_alive()
