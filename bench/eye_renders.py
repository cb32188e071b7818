"""Gaze read back from Workbench renders of the default avatar whose eyes are turned by known angles.

    python bench/eye_renders.py [--size 512]

The avatar of ``operators/expression_render.ExpressionStudio`` (a throw-away scene); each eye object is turned
about its own centre. The studio gives the eyes the skin's colour in Workbench, so here the eye's white and
its "Avatar Iris" slot get their own colours again (this scene only). Each render is tracked as a still and
read by ``landmarks.eyes.read_eyes``; the angles printed are relative to the render looking straight ahead
(as the product's neutral is). Yaw > 0 is the avatar's own left (the image's +x), pitch > 0 is up.
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path

import numpy as np

from common import one_thread

#: (yaw, pitch) degrees of the eyes relative to the head
DIRECTIONS = ((0, 0), (-20, 0), (-10, 0), (10, 0), (20, 0), (0, 15), (0, -15), (15, 10), (-15, -10))
EYE_WHITE, IRIS = (0.9, 0.9, 0.88, 1.0), (0.12, 0.07, 0.035, 1.0)


def render_directions(folder: Path, size: int) -> dict[tuple[int, int], Path]:
    import bpy  # noqa: F401  (the bpy module brings mathutils)
    from mathutils import Matrix

    from emotional_avatar.cli.blender_layer import import_blender_module

    studio_module = import_blender_module("operators.expression_render")
    studio = studio_module.ExpressionStudio("workbench", size)
    studio.set_light(studio_module.Light())
    eyes = [o for o in studio.head.children if o.name.startswith("Avatar Eye")]
    for eye in eyes:
        for material in eye.data.materials:
            material.diffuse_color = IRIS if material.name.startswith("Avatar Iris") else EYE_WHITE
    rest = {eye.name: eye.matrix_basis.copy() for eye in eyes}
    paths = {}
    for yaw, pitch in DIRECTIONS:
        # the eye mesh looks along its +Z with +Y up and +X the avatar's left: yaw about Y, pitch about -X
        turn = Matrix.Rotation(math.radians(yaw), 4, 'Y') @ Matrix.Rotation(math.radians(-pitch), 4, 'X')
        for eye in eyes:
            centre = rest[eye.name].to_translation()
            eye.matrix_basis = Matrix.Translation(centre) @ turn @ Matrix.Translation(-centre) @ rest[eye.name]
        paths[(yaw, pitch)] = folder / f"gaze_{yaw}_{pitch}.png"
        studio.render(str(paths[(yaw, pitch)]))
    studio.close()
    return paths


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=512)
    args = parser.parse_args()
    one_thread()
    import cv2

    from emotional_avatar.landmarks import FaceTracker
    from emotional_avatar.landmarks.eyes import read_eyes
    from emotional_avatar.landmarks.iris import IrisModel

    with tempfile.TemporaryDirectory() as tmp:
        paths = render_directions(Path(tmp), args.size)
        tracker, model = FaceTracker(), IrisModel()
        readings = {}
        for direction, path in paths.items():
            rgb = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
            result = tracker.process_image(rgb)
            readings[direction] = read_eyes(model, rgb, result.landmarks) if result.face_found else None
    straight = readings[(0, 0)]
    print(f"{'true yaw, pitch':>16}   openness (R, L)   read yaw (R, L, mean)   read pitch (R, L, mean)")
    errors = []
    for (yaw, pitch), reading in readings.items():
        if reading is None:
            print(f"{yaw:>7}, {pitch:>6}   no face found")
            continue
        d = reading - straight
        errors.append((yaw, pitch, d[:, 1].mean() - yaw, d[:, 2].mean() - pitch))
        print(f"{yaw:>7}, {pitch:>6}   {reading[0, 0]:.3f}, {reading[1, 0]:.3f}      "
              f"{d[0, 1]:6.1f} {d[1, 1]:6.1f} {d[:, 1].mean():6.1f}      "
              f"{d[0, 2]:6.1f} {d[1, 2]:6.1f} {d[:, 2].mean():6.1f}")
    errors = np.array(errors)
    turned_yaw, turned_pitch = np.abs(errors[errors[:, 0] != 0, 2]), np.abs(errors[errors[:, 1] != 0, 3])
    # each axis over the renders turned along it (the straight render is the reference, so it is left out)
    print(f"median |error| of the eyes' mean: yaw {np.median(turned_yaw):.1f} deg over {len(turned_yaw)} renders "
          f"turned aside, pitch {np.median(turned_pitch):.1f} deg over {len(turned_pitch)} turned up or down")


if __name__ == "__main__":
    main()
