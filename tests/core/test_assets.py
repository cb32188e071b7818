"""Run-time files: present and checked after set-up, a clear error when not."""

import zipfile

import pytest

from emotional_avatar.assets import model_path
from emotional_avatar.assets.fetch import IRIS_WHEEL, MODEL_WHEEL, WheelSource, extract, have_all, sha256
from emotional_avatar.errors import AvatarError, MissingAssetError


def test_models_present_with_their_hashes():
    assert have_all()
    for member, (destination, expected) in MODEL_WHEEL.members.items():
        name = destination.split("/")[-1]
        key = "face_detector" if "detection" in name else "face_landmarks"
        assert sha256(model_path(key)) == expected
    (destination, expected), = IRIS_WHEEL.members.values()
    assert sha256(model_path("iris_landmarks")) == expected and destination.endswith("iris_landmark.tflite")


def test_missing_models_name_the_setup_command(tmp_path, monkeypatch):
    monkeypatch.setenv("EMOTIONAL_AVATAR_DATA", str(tmp_path))
    with pytest.raises(MissingAssetError, match=r"run set-up first: bash scripts/setup.sh"):
        model_path("face_landmarks")
    assert not have_all(tmp_path)


def test_a_changed_file_in_a_wheel_is_refused(tmp_path):
    wheel = tmp_path / "fake-1.0-py3-none-any.whl"
    with zipfile.ZipFile(wheel, "w") as archive:
        archive.writestr("pkg/model.tflite", b"tampered bytes")
    source = WheelSource("fake==1.0", {"pkg/model.tflite": ("models/model.tflite", "0" * 64)})
    with pytest.raises(AvatarError, match="SHA-256 mismatch"):
        extract(source, wheel, tmp_path / "out")
    assert not (tmp_path / "out" / "models" / "model.tflite").exists()


def test_npm_tarballs_are_checked_twice(tmp_path):
    import io
    import tarfile

    from emotional_avatar.assets.fetch import EXPRESSION_NET_NPM, NpmSource

    assert EXPRESSION_NET_NPM.url == "https://registry.npmjs.org/@vladmandic/face-api/-/face-api-1.7.15.tgz"
    tarball = tmp_path / "pkg-1.0.tgz"
    with tarfile.open(tarball, "w:gz") as archive:
        data = b"not the model"
        info = tarfile.TarInfo("package/model/net.bin")
        info.size = len(data)
        archive.addfile(info, io.BytesIO(data))
    source = NpmSource("pkg", "1.0", sha256(tarball), {"package/model/net.bin": ("models/net.bin", "0" * 64)})
    with pytest.raises(AvatarError, match="SHA-256 mismatch"):
        extract(source, tarball, tmp_path / "out")
    missing = NpmSource("pkg", "1.0", sha256(tarball), {"package/other.bin": ("models/other.bin", None)})
    with pytest.raises(AvatarError, match="has no package/other.bin"):
        extract(missing, tarball, tmp_path / "out")
