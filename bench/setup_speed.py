"""Avatar Set-up's time on the default avatar and on foreign heads made from it by code (bpy module).

    .venv/blender45/bin/python bench/setup_speed.py [--heads default remeshed subdivided reshaped]

What is timed: ``bpy.ops.avatar.setup_avatar('EXEC_DEFAULT')`` as a user runs it on the selected head: a
headless render of the face, the landmark detector on it, 100 handles ray-cast onto the mesh, the
thin-shell basis, and the expression and detail shape keys written (not the accessories). The heads, each
made in a fresh scene from the default avatar (its eyes kept, its ARKit shape keys removed first, as a
foreign head has none):
- default: the default avatar as Add Default Avatar makes it (its shape keys kept);
- remeshed: subdivided once, then collapsed (Decimate) to about 6k vertices and triangulated: another
  topology, no vertex where the default head has one (Blender's voxel Remesh closes the open neck into a
  thin shell, on which no face was found: measured, not used);
- subdivided: Decimate (collapse, 0.5), Subdivision Surface until it passes 70k vertices, then Decimate
  (collapse) down to about 70k;
- reshaped: other proportions (wider at the brow than the jaw, shallower, taller; non-affine);
- foreign_*: the foreign heads of the legibility issue (tests/heads/foreign.py: voxel-remeshed with a closed
  mouth, dense, reshaped in metres with Z up, a slit mouth with loose eyes and teeth, centimetres with Y up, a
  face-only mask), built before the clock starts.
A head whose set-up fails is reported with the error, not timed.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import figures  # noqa: E402

FOREIGN = ("remeshed", "dense", "reshaped", "slit", "centimetres", "mask")     # tests/heads/foreign.py HEAD_NAMES
HEADS = ("default", "remeshed", "subdivided", "reshaped", *(f"foreign_{name}" for name in FOREIGN))
TARGET_VERTICES = 70_000
REMESH_VERTICES = 6_000


def apply_modifier(obj, kind: str, **settings) -> None:
    """Add a modifier of ``kind`` with ``settings`` to ``obj`` and apply it."""
    import bpy

    mod = obj.modifiers.new(kind.lower(), kind)
    for name, value in settings.items():
        setattr(mod, name, value)
    with bpy.context.temp_override(object=obj, active_object=obj):
        bpy.ops.object.modifier_apply(modifier=mod.name)


def reshape(obj) -> None:
    """Wider towards the top, shallower, taller (the mesh's own axes: y up, z forward)."""
    co = np.empty(len(obj.data.vertices) * 3)
    obj.data.vertices.foreach_get("co", co)
    v = co.reshape(-1, 3)
    up = 1 if np.ptp(v[:, 1]) >= np.ptp(v[:, 2]) else 2          # Blender's frame may have z up
    depth = 2 if up == 1 else 1
    t = (v[:, up] - v[:, up].min()) / np.ptp(v[:, up])
    v[:, 0] *= 0.95 + 0.3 * t
    v[:, depth] *= 0.85
    v[:, up] *= 1.1
    obj.data.vertices.foreach_set("co", v.ravel())
    obj.data.update()


def make_head(kind: str):
    """A fresh scene with the default avatar, turned into the ``kind`` head; returns the head object."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    if kind.startswith("foreign_"):
        sys.path.insert(0, str(ROOT / "tests"))
        from heads.foreign import HEAD_NAMES, build_head

        assert set(FOREIGN) == set(HEAD_NAMES), f"tests/heads/foreign.py has the heads {HEAD_NAMES}"
        return build_head(kind.removeprefix("foreign_"))
    bpy.ops.avatar.add_default_avatar('EXEC_DEFAULT')
    head = bpy.context.active_object
    if kind == "default":
        return head
    head.shape_key_clear()
    if kind == "remeshed":
        apply_modifier(head, "SUBSURF", levels=1, render_levels=1)
        apply_modifier(head, "DECIMATE", decimate_type='COLLAPSE', ratio=REMESH_VERTICES / len(head.data.vertices))
        apply_modifier(head, "TRIANGULATE", quad_method='BEAUTY')
    elif kind == "subdivided":
        apply_modifier(head, "DECIMATE", decimate_type='COLLAPSE', ratio=0.5)
        while len(head.data.vertices) < TARGET_VERTICES:
            apply_modifier(head, "SUBSURF", levels=1, render_levels=1)
        apply_modifier(head, "DECIMATE", decimate_type='COLLAPSE', ratio=TARGET_VERTICES / len(head.data.vertices))
    elif kind == "reshaped":
        reshape(head)
    return head


def time_setup(kind: str) -> tuple[int, float | None, str]:
    """(vertices, seconds of Avatar Set-up or None, the operator's result or error)."""
    import bpy

    head = make_head(kind)
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == head)
    bpy.context.view_layer.objects.active = head
    n = len(head.data.vertices)
    t0 = time.perf_counter()
    try:
        result = bpy.ops.avatar.setup_avatar('EXEC_DEFAULT')
    except RuntimeError as exc:                     # the operator reported an error
        return n, None, str(exc).strip().splitlines()[-1]
    seconds = time.perf_counter() - t0
    return n, (seconds if 'FINISHED' in result else None), str(set(result))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--heads", nargs="+", default=list(HEADS), choices=HEADS)
    args = parser.parse_args(argv)
    from emotional_avatar.cli.blender_layer import register_extension

    register_extension()
    for kind in args.heads:
        n, seconds, result = time_setup(kind)
        figures.value(f"{kind}_vertices", n, "vertices", f"vertices of the {kind} head")
        if seconds is None:
            print(f"{kind:<11} {n:>6} vertices: set-up failed: {result}")
            continue
        print(f"{kind:<11} {n:>6} vertices: Avatar Set-up {seconds:.2f} s ({result})")
        figures.value(f"{kind}_seconds", seconds, "s", f"Avatar Set-up on the {kind} head ({n} vertices): face "
                      "render, landmarks, 100 handles ray-cast, basis, expression and detail keys written")
    sys.stdout.flush()
    os._exit(0)                          # the bpy module may hang in its static destructors at exit


if __name__ == "__main__":
    sys.exit(main())
