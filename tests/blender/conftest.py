"""Blender tests run under the bpy module. ``ext`` is the extension package, registered."""

import pytest

import bpy  # noqa: E402  (a missing bpy must fail the suite, never skip it)


@pytest.fixture(scope="session")
def ext():
    """The checkout mounted as the extension package (see emotional_avatar/cli/blender_layer.py)."""
    from emotional_avatar.cli.blender_layer import register_extension, unregister_extension

    package = register_extension()
    yield package
    unregister_extension()


@pytest.fixture
def empty_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene
