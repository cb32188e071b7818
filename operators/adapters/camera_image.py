"""The "EA Camera Preview" image: what the capture source sees, for live mode and calibration."""

from __future__ import annotations

import bpy

PREVIEW_IMAGE = "EA Camera Preview"


def write_preview(pixels, size) -> bpy.types.Image:
    """Copy flat float32 RGBA ``pixels`` of ``size`` (w, h) into the preview image (made on first use)."""
    image = bpy.data.images.get(PREVIEW_IMAGE)
    if image is None:
        image = bpy.data.images.new(PREVIEW_IMAGE, size[0], size[1], alpha=False)
    elif tuple(image.size) != tuple(size):
        image.scale(size[0], size[1])
    image.pixels.foreach_set(pixels)
    image.update()
    return image
