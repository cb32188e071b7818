"""Gaze read back from Workbench renders of the default avatar whose eyes are turned by known angles.

    python bench/eye_renders.py [--size 512] [--keep FOLDER]

The avatar of ``operators/expression_render.ExpressionStudio`` (a throw-away scene); each eye object is turned
about its own centre (the eyeball's). The studio gives the eyes the skin's colour in Workbench, so here the
eye's white and its "Avatar Iris" slot get their own colours again (this scene only). Each render is tracked as
a still and read by ``landmarks.eyes``; the angles printed are relative to the render of the same view looking
straight ahead (as the product's neutral is). Yaw > 0 is the avatar's own left (the image's +x), pitch > 0 up.

Two sets: the development set (``DEVELOPMENT``: one light, the head straight, its angles), on which the eyeball
model's radii per axis (``landmarks.eyes.YAW_RADIUS_PER_WIDTH``, ``PITCH_RADIUS_PER_WIDTH``) were fitted, and
the test set (``TEST``: other angles, two other lights, two head poses). The least-squares radii of the
development set are printed too (what the constants were read from).
"""

from __future__ import annotations

import argparse
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import figures
from common import one_thread

#: (yaw, pitch) degrees of the eyes relative to the head; (0, 0) first, the reference of its view
DEVELOPMENT_DIRECTIONS = ((0, 0), (-20, 0), (-10, 0), (10, 0), (20, 0), (0, 15), (0, -15), (0, 8), (0, -8),
                          (15, 10), (-15, -10))
TEST_DIRECTIONS = ((0, 0), (-25, 0), (-15, 0), (-5, 0), (5, 0), (15, 0), (25, 0), (0, 20), (0, 10), (0, -10),
                   (0, -20), (10, -12), (-10, 12), (20, 15), (-20, -15))
EYE_WHITE, IRIS = (0.9, 0.9, 0.88, 1.0), (0.12, 0.07, 0.035, 1.0)
#: the radius anatomy gives both axes (the model's before the per-axis fit), printed for comparison
ANATOMY_RADIUS = 0.35


@dataclass(frozen=True)
class View:
    """One light and head pose (degrees: yaw to the avatar's left, pitch chin up) the eye directions are rendered in."""

    name: str
    light: dict
    head: tuple[float, float]
    directions: tuple


DEVELOPMENT = (View("default light, head straight", {}, (0, 0), DEVELOPMENT_DIRECTIONS),)
TEST = (View("studio.sl light turned 40 deg, head straight", {"studio_light": "studio.sl", "studio_rotation": 40.0},
             (0, 0), TEST_DIRECTIONS),
        View("outdoor.sl light, darker skin, head 15 deg to its left",
             {"studio_light": "outdoor.sl", "surface": (0.62, 0.42, 0.32)}, (15, 0), TEST_DIRECTIONS),
        View("default light, head 15 deg to its right and 10 deg up", {}, (-15, 10), TEST_DIRECTIONS))


def render_views(views, folder: Path, size: int) -> dict:
    """{(view name, yaw, pitch): PNG path} of every view's directions."""
    import bpy  # noqa: F401  (the bpy module brings mathutils)
    from mathutils import Matrix

    from emotional_avatar.cli.blender_layer import import_blender_module

    studio_module = import_blender_module("operators.adapters.expression_render")
    studio = studio_module.ExpressionStudio("workbench", size)
    eyes = [o for o in studio.head.children if o.name.startswith("Avatar Eye")]
    rest = {eye.name: eye.matrix_basis.copy() for eye in eyes}
    paths = {}
    for number, view in enumerate(views):
        studio.set_light(studio_module.Light(**view.light))
        for eye in eyes:                 # after set_light, which gives the eyes the skin's colour
            for material in eye.data.materials:
                material.diffuse_color = IRIS if material.name.startswith("Avatar Iris") else EYE_WHITE
        studio.set_pose(*view.head)
        for yaw, pitch in view.directions:
            # the eye mesh looks along its +Z with +Y up and +X the avatar's left: yaw about Y, pitch about -X
            turn = Matrix.Rotation(math.radians(yaw), 4, 'Y') @ Matrix.Rotation(math.radians(-pitch), 4, 'X')
            for eye in eyes:
                centre = rest[eye.name].to_translation()
                eye.matrix_basis = Matrix.Translation(centre) @ turn @ Matrix.Translation(-centre) @ rest[eye.name]
            paths[(view.name, yaw, pitch)] = folder / f"view{number}_gaze_{yaw}_{pitch}.png"
            studio.render(str(paths[(view.name, yaw, pitch)]))
    studio.close()
    return paths


def read_points(paths: dict) -> dict:
    """{key: the iris network's EyePoints} of each render (None where no face was found)."""
    import cv2

    from emotional_avatar.landmarks import FaceTracker
    from emotional_avatar.landmarks.iris import IrisModel

    tracker, model = FaceTracker(), IrisModel()
    points = {}
    for key, path in paths.items():
        rgb = cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)
        result = tracker.process_image(rgb)
        points[key] = model.run(rgb, result.landmarks) if result.face_found else None
    return points


def offsets(points) -> np.ndarray:
    """Per eye the iris centre's offset from the corners' midpoint (along the eye line, up), in eye widths (2, 2)."""
    from emotional_avatar.landmarks.eyes import _eye_frames

    centre, axis, width = _eye_frames(points)
    normal = np.stack([axis[:, 1], -axis[:, 0]], axis=1)
    offset = points.iris[:, 0, :2] - centre
    return np.stack([np.einsum("ei,ei->e", offset, axis), np.einsum("ei,ei->e", offset, normal)], 1) / width[:, None]


def fitted_radii(views, points: dict) -> tuple[float, float]:
    """Least-squares radii (yaw, pitch) in eye widths: offset change against the sine of the angle, both eyes."""
    rows = []
    for view in views:
        straight = offsets(points[(view.name, 0, 0)])
        for yaw, pitch in view.directions[1:]:
            if points[(view.name, yaw, pitch)] is not None:
                change = offsets(points[(view.name, yaw, pitch)]) - straight
                rows += [(math.sin(math.radians(yaw)), math.sin(math.radians(pitch)), *c) for c in change]
    sy, sp, du, dv = np.array(rows).T
    return float(du @ sy / (sy @ sy)), float(dv @ sp / (sp @ sp))


def errors_of(views, points: dict, radii=None) -> dict:
    """{view name: rows (yaw, pitch, read yaw, read pitch, per-eye yaw (2), per-eye pitch (2), openness (2))}
    of each render the face was found on, read relative to the view's straight render."""
    from emotional_avatar.landmarks.eyes import measure

    def read(found):
        return measure(found) if radii is None else measure(found, radii)

    out = {}
    for view in views:
        straight, rows = read(points[(view.name, 0, 0)]), []
        for yaw, pitch in view.directions[1:]:
            if points[(view.name, yaw, pitch)] is not None:
                reading = read(points[(view.name, yaw, pitch)])
                d = reading - straight
                rows.append((yaw, pitch, d[:, 1].mean(), d[:, 2].mean(), *d[:, 1], *d[:, 2], *reading[:, 0]))
        out[view.name] = np.array(rows)
    return out


def summary(rows: np.ndarray) -> str:
    """Median and worst |error| of the eyes' mean, each axis over the renders turned along it."""
    parts = []
    for axis, column in (("yaw", 0), ("pitch", 1)):
        turned = rows[:, column] != 0
        e = np.abs(rows[turned, column + 2] - rows[turned, column])
        parts.append(f"{axis} median {np.median(e):.1f}, worst {e.max():.1f} deg over {len(e)}")
    return "; ".join(parts)


def report(label: str, views, points: dict) -> np.ndarray:
    """Print each render's reading and the errors per view and over the set; return the set's rows."""
    print(f"\n{label}")
    print(f"{'true yaw, pitch':>16}   openness (R, L)   read yaw (R, L, mean)   read pitch (R, L, mean)")
    errors = errors_of(views, points)
    for view in views:
        print(f"  {view.name}")
        for yaw, pitch, my, mp, yr, yl, pr, pl, opr, opl in errors[view.name]:
            print(f"{yaw:>7.0f}, {pitch:>6.0f}   {opr:.3f}, {opl:.3f}      {yr:6.1f} {yl:6.1f} {my:6.1f}      "
                  f"{pr:6.1f} {pl:6.1f} {mp:6.1f}")
        print(f"  -> {summary(errors[view.name])}")
        missing = len(view.directions) - 1 - len(errors[view.name])
        if missing:
            print(f"  ({missing} renders: no face found)")
    rows = np.concatenate(list(errors.values()))
    print(f"  the set: {summary(rows)}")
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--keep", type=Path, help="a folder to keep the renders in (default: thrown away)")
    args = parser.parse_args()
    one_thread()
    from emotional_avatar.landmarks.eyes import PITCH_RADIUS_PER_WIDTH, YAW_RADIUS_PER_WIDTH

    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        points = read_points(render_views(DEVELOPMENT + TEST, folder, args.size))
    yaw_radius, pitch_radius = fitted_radii(DEVELOPMENT, points)
    print(f"development set's least-squares radii: yaw {yaw_radius:.3f}, pitch {pitch_radius:.3f} eye widths "
          f"(the model's: {YAW_RADIUS_PER_WIDTH}, {PITCH_RADIUS_PER_WIDTH})")
    report("development set (the radii were fitted here)", DEVELOPMENT, points)
    rows = report("test set (other angles, lights and head poses)", TEST, points)
    for label, views in (("development", DEVELOPMENT), ("test", TEST)):
        anatomy = np.concatenate(list(errors_of(views, points, (ANATOMY_RADIUS, ANATOMY_RADIUS)).values()))
        print(f"{label} set with one radius for both axes ({ANATOMY_RADIUS}, anatomy): {summary(anatomy)}")
    for axis, column in (("yaw", 0), ("pitch", 1)):
        turned = rows[:, column] != 0
        figures.value(f"gaze_render_{axis}_error_median", float(np.median(np.abs(rows[turned, column + 2]
                      - rows[turned, column]))), "deg",
                      f"median |{axis} error| of the eyes' mean over the test set's renders turned along it")

if __name__ == "__main__":
    main()
