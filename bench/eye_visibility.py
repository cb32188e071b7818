"""Open and closed eyes on Cycles renders of the default avatar: is the iris seen, do the lids cover the eye?

    .venv/blender45/bin/python bench/eye_visibility.py [--size 384] [--samples 8] [--out build/eyes]

The default avatar with its accessories, set up (``operators/jobs.py: default_scene``), seen by a camera
framing both eyes, turned by its "EA Head Turn" empty (0, 4, 10 and 18 degrees of yaw). Cases: the blink
keys ("EA blink L/R") at 0, 0.5 and 1 on each eye, the gaze keys at 0.5 and 1, and the four "EA <expression>"
keys at 1. Each case is a beauty render (Cycles, few samples, denoised; kept for the contact sheet) and a
mask pass (``operators/eye_check.py``: iris red, sclera green, the rest black), whose pixels inside each
eye's projected disc say whether that eye shows its iris (open) or nothing of the eyeball (closed). An eye
counts as open only if the beauty render also draws the iris there ("dark": the share of the mask's iris
pixels darker than 0.6 x the sclera's median, above 0.3; a blank white eyeball scores ~0).
Prints a table and "open eyes with iris: a/b, closed eyes covered: c/d"; an eye at blink 0.5 is counted
in neither (half-closed: reported only). The contact sheet goes to <out>/eye_visibility_sheet.png.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

YAWS = (0.0, 4.0, 10.0, 18.0)
EXPRESSION_YAWS = (0.0, 10.0)


def cases() -> list[tuple[str, float, dict[str, float]]]:
    """(label, yaw degrees, key values) of every render; keys not named are 0."""
    from emotional_avatar.animation import EXPRESSIONS
    from emotional_avatar.animation.patterns import BLINK_KEYS, GAZE_KEYS, expression_key

    left, right = BLINK_KEYS["left"], BLINK_KEYS["right"]
    blinks = {"open": {}, "L 0.5": {left: 0.5}, "L 1": {left: 1.0}, "R 1": {right: 1.0},
              "L 1, R 0.5": {left: 1.0, right: 0.5}, "both 1": {left: 1.0, right: 1.0}}
    out = [(f"blink {name}", yaw, keys) for yaw in YAWS for name, keys in blinks.items()]
    out += [(f"gaze {direction} {w:g}", yaw, {key: w}) for yaw in (0.0, 10.0)
            for direction, key in GAZE_KEYS.items() for w in (0.5, 1.0)]
    out += [(f"EA {name} 1", yaw, {expression_key(name): 1.0}) for yaw in EXPRESSION_YAWS for name in EXPRESSIONS]
    return out


def expected_state(keys: dict[str, float], side: str) -> str:
    """'closed' at blink 1, 'half' at a blink between, else 'open' (an expression's own lids included)."""
    from emotional_avatar.animation.patterns import BLINK_KEYS

    blink = keys.get(BLINK_KEYS[side], 0.0)
    return "closed" if blink >= 1.0 else "half" if blink > 0.0 else "open"


class EyeScene:
    """The set-up default avatar, lit, a camera on its eyes; ``show`` poses it, ``counts`` reads the eyes."""

    def __init__(self, size: int, samples: int):
        import bpy
        from mathutils import Vector

        from emotional_avatar.cli.blender_layer import import_blender_module, register_extension

        register_extension()
        jobs, preview = import_blender_module("operators.jobs"), import_blender_module("operators.adapters.preview")
        self.check = import_blender_module("operators.adapters.eye_check")
        self.head = jobs.default_scene(accessories=True)
        self.scene = bpy.context.scene
        camera = preview.add_camera_and_lights(self.scene, self.head)
        preview.configure_render(self.scene, "cycles", (size, size // 2), samples)
        eyes = self.check.eyes_of(self.head)
        bpy.context.view_layer.update()
        middle = sum((e.matrix_world.translation for e in eyes), Vector()) / 2
        camera.location = middle + Vector((0.0, -0.35, 0.0))           # 35 cm in front, 85 mm: both eyes and brows
        camera.data.sensor_fit = 'HORIZONTAL'
        self.control = import_blender_module("operators.adapters.head_turn").control_of(self.head)
        self.keys = [*self.head.data.shape_keys.key_blocks, *eyes[0].data.shape_keys.key_blocks]
        self.render_png = preview.render_png

    def show(self, yaw: float, values: dict[str, float]) -> None:
        half = math.radians(yaw) / 2
        self.control.rotation_quaternion = (math.cos(half), 0.0, math.sin(half), 0.0)   # about the face's up
        for key in self.keys:
            if key.name.startswith("EA "):
                key.value = values.get(key.name, 0.0)
        missing = set(values) - {k.name for k in self.keys}
        if missing:
            raise SystemExit(f"the avatar has no keys {sorted(missing)}")

    def counts(self, beauty_png: Path):
        import cv2

        beauty = cv2.cvtColor(cv2.imread(str(beauty_png)), cv2.COLOR_BGR2RGB)
        return self.check.count_eye_pixels(self.scene, self.head, beauty)


def contact_sheet(images: list[tuple[str, Path]], path: Path, columns: int = 4) -> None:
    import cv2

    tiles = []
    for label, image_path in images:
        tile = cv2.imread(str(image_path))
        cv2.putText(tile, label, (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 255, 0), 1, cv2.LINE_AA)
        tiles.append(tile)
    blank = np.zeros_like(tiles[0])
    tiles += [blank] * (-len(tiles) % columns)
    rows = [np.hstack(tiles[i:i + columns]) for i in range(0, len(tiles), columns)]
    cv2.imwrite(str(path), np.vstack(rows))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=384, help="render width in pixels (height: half)")
    parser.add_argument("--samples", type=int, default=8, help="Cycles samples of the beauty renders")
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "eyes")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    bench = EyeScene(args.size, args.samples)
    print(f"set-up {time.perf_counter() - t0:.1f} s; Cycles {args.size}x{args.size // 2}, {args.samples} samples")
    print(f"{'case':<20}{'yaw':>5}  {'eye':<4}{'disc':>6}{'iris':>6}{'sclera':>7}  {'iris at (x, y)':<16}"
          f"{'dark':>5}  {'seen':<8}{'expected':<9}")
    tally = {"open": [0, 0], "closed": [0, 0]}
    sheet = []
    for index, (label, yaw, values) in enumerate(cases()):
        bench.show(yaw, values)
        image = args.out / f"eye_case_{index:02d}.png"
        bench.render_png(bench.scene, str(image))
        sheet.append((f"{label}, {yaw:g} deg", image))
        for side, count in zip(("left", "right"), bench.counts(image)):
            seen = "open" if count.is_open and count.iris_drawn else "closed" if count.is_closed else "partial"
            expected = expected_state(values, side)
            if expected in tally:
                tally[expected][0] += seen == expected
                tally[expected][1] += 1
            mark = "" if expected == "half" or seen == expected else "  <-- not as expected"
            print(f"{label:<20}{yaw:>5g}  {side[0].upper():<4}{count.disc:>6}{count.iris:>6}{count.sclera:>7}  "
                  f"({count.iris_offset[0]:+.2f}, {count.iris_offset[1]:+.2f})  {count.iris_dark:>5.2f}  {seen:<8}{expected:<9}{mark}")
    contact_sheet(sheet, args.out / "eye_visibility_sheet.png")
    print(f"open eyes with iris: {tally['open'][0]}/{tally['open'][1]}, "
          f"closed eyes covered: {tally['closed'][0]}/{tally['closed'][1]}")
    print(f"contact sheet: {args.out / "eye_visibility_sheet.png"}; {time.perf_counter() - t0:.0f} s in all")
    return 0


if __name__ == "__main__":
    sys.exit(main())
