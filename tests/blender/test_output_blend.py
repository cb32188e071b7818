"""The .blend a bake writes: through the project's writer, the previous file kept, bad paths refused up front.

The issue: two runs of ``bake --out precious.blend`` kept only one ``.blend1``, so the original was lost.
"""

import cv2
import pytest
import bpy

from testdata import shared

SMILE = ("video", "smile_neutral_640x360.mp4")


def _objects_in(path) -> list[str]:
    with bpy.data.libraries.load(str(path)) as (data_from, _):
        return sorted(data_from.objects)


@pytest.fixture(scope="module")
def avatar_file(ext, tmp_path_factory):
    """A set-up default avatar (no accessories) saved as a .blend, and a 6-frame clip of the smile video."""
    from emotional_avatar_extension.operators.jobs import default_scene

    folder = tmp_path_factory.mktemp("blend_out")
    default_scene(accessories=False)
    blend = folder / "avatar.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    clip = folder / "clip"
    clip.mkdir()
    capture = cv2.VideoCapture(str(shared(*SMILE)))
    for i in range(6):
        ok, bgr = capture.read()
        assert ok
        cv2.imwrite(str(clip / f"{i:03d}.png"), bgr)
    capture.release()
    return blend, clip


def test_two_bakes_into_one_file_keep_the_original(avatar_file, tmp_path):
    from emotional_avatar_extension.operators.jobs import run_bake

    blend, clip = avatar_file
    precious = tmp_path / "precious.blend"
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.data.objects.new("the user's original", None)
    bpy.context.scene.collection.objects.link(bpy.data.objects["the user's original"])
    bpy.ops.wm.save_as_mainfile(filepath=str(precious))
    for _ in range(2):
        run_bake(clip, precious, blend=blend, log=lambda *_: None)
        assert bpy.data.filepath == str(blend)               # saved as a copy: the open file keeps its path
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert _objects_in(tmp_path / "precious.blend1") == ["the user's original"]
    baked = _objects_in(precious)
    assert baked == _objects_in(blend) and _objects_in(tmp_path / "precious.blend2") == baked    # the first bake
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]      # no temp left behind


def test_bad_output_is_refused_before_the_bake(avatar_file, tmp_path):
    from emotional_avatar.errors import OutputError
    from emotional_avatar_extension.operators.jobs import run_bake

    blend, clip = avatar_file
    bpy.ops.wm.read_factory_settings(use_empty=True)
    before = blend.read_bytes()
    for out, match in ((tmp_path / "missing" / "o.blend", "does not exist"), (blend, "one of the inputs"),
                       (tmp_path, "is a folder")):
        with pytest.raises(OutputError, match=match):
            run_bake(clip, out, blend=blend, log=lambda *_: None)
        assert not bpy.data.filepath                        # failed before the .blend was even opened
    assert blend.read_bytes() == before
