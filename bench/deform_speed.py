"""Speed of the thin-shell basis: set-up, per-frame ``B @ u_H``, libigl from scratch, Blender's modifiers.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python bench/deform_speed.py [--sizes 10k 50k] [--no-blender]

Meshes: the MakeHuman head cut from base.obj, subdivided (linear quad split) to ~10k and ~50k
vertices; 100 handles spread over the face (farthest-point sampling); a 0.15 dm band at the cut
held still. ks = 0 (pure biharmonic) so that every method solves the same problem.
Blender's Laplacian Deform (anchors = handles + still band, moved by a shape key before it) is
timed through the depsgraph; it treats anchors as soft constraints, so how far it misses the
handles is printed too. Needs bpy for the Blender rows (the core never imports it).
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

from emotional_avatar.deform import DeformationBasis, mesh_triangles  # noqa: E402
from emotional_avatar.mesh import read_obj  # noqa: E402
from meshes import subdivide, top_cut  # noqa: E402

BASE = ROOT.parent / "shared" / "data" / "meshes" / "makehuman" / "base" / "base.obj"
SIZES = {"10k": (2550, 1), "50k": (3150, 2)}        # vertices kept from the top, subdivisions


def farthest_points(P: np.ndarray, count: int) -> np.ndarray:
    """Greedy farthest-point sample of ``count`` rows of ``P`` (deterministic: starts at row 0)."""
    chosen = [0]
    dist = np.linalg.norm(P - P[0], axis=1)
    for _ in range(count - 1):
        chosen.append(int(dist.argmax()))
        dist = np.minimum(dist, np.linalg.norm(P - P[chosen[-1]], axis=1))
    return np.array(chosen)


def problem(base, size: str, n_handles: int = 100):
    """Mesh, handle indices, still indices and one frame of handle displacements."""
    keep, levels = SIZES[size]
    mesh = top_cut(base, keep)
    for _ in range(levels):
        mesh = subdivide(mesh)
    V = mesh.vertices
    face = np.flatnonzero((V[:, 2] > 0.55) & (V[:, 1] > V[:, 1].min() + 0.4))
    handles = face[farthest_points(V[face], n_handles)]
    still = np.flatnonzero(V[:, 1] < V[:, 1].min() + 0.15)
    # a smooth, expression-like frame (neighbouring handles move alike), up to ~0.05 dm
    P = V[handles] - V[handles].mean(axis=0)
    u_h = 0.05 * np.stack([np.sin(2 * P[:, 0] + 1), np.cos(1.5 * P[:, 1]) * np.sin(P[:, 0]),
                           np.sin(2 * P[:, 2] + P[:, 0])], axis=1)
    return mesh, handles, still, u_h


def time_ours(mesh, handles, still, u_h, reps: int = 300):
    t0 = time.perf_counter()
    basis = DeformationBasis(ks=0.0, kb=1.0).fit(mesh, handles, fixed=still)
    setup = time.perf_counter() - t0
    u32 = u_h.astype(np.float32)
    out = np.zeros((mesh.n_vertices, 3), dtype=np.float32)
    basis.apply(u32, out=out)
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        basis.apply(u32, out=out)
        times.append(time.perf_counter() - t)
    return basis, setup, float(np.median(times)), out.copy()


def time_igl(mesh, handles, still, u_h, reps: int = 3):
    import igl

    V, F = mesh.vertices, mesh_triangles(mesh)
    b = np.concatenate([handles, still])
    bc = np.concatenate([u_h, np.zeros((len(still), 3))])
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        W = igl.harmonic(V, F, b, bc, 2)
        times.append(time.perf_counter() - t)
    return float(np.median(times)), W


def time_blender_laplacian(mesh, handles, still, u_h, reps: int = 3):
    """Blender's Laplacian Deform: seconds per depsgraph evaluation, and the evaluated displacements."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    me = bpy.data.meshes.new("bench")
    me.from_pydata(mesh.vertices.tolist(), [], [p.tolist() for p in mesh.polygons()])
    obj = bpy.data.objects.new("bench", me)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    group = obj.vertex_groups.new(name="anchors")
    group.add(np.concatenate([handles, still]).tolist(), 1.0, "REPLACE")
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="frame")
    co = mesh.vertices.copy()
    co[handles] += u_h
    key.data.foreach_set("co", co.astype(np.float32).ravel())
    key.value = 0.0
    mod = obj.modifiers.new("lap", "LAPLACIANDEFORM")
    mod.vertex_group = "anchors"
    mod.iterations = 1
    with bpy.context.temp_override(object=obj, active_object=obj):
        bpy.ops.object.laplaciandeform_bind(modifier=mod.name)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    times, positions = [], None
    for i in range(reps + 1):
        key.value = 1.0 if i % 2 == 0 else 0.999
        t = time.perf_counter()
        depsgraph.update()
        evaluated = obj.evaluated_get(depsgraph)
        positions = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
        evaluated.data.vertices.foreach_get("co", positions)
        if i:                                   # the first evaluation after binding is not a frame
            times.append(time.perf_counter() - t)
    key.value = 1.0
    depsgraph.update()
    positions = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    obj.evaluated_get(depsgraph).data.vertices.foreach_get("co", positions)
    return float(np.median(times)), positions.reshape(-1, 3) - mesh.vertices


def time_following(reps: int = 200):
    """Accessory following on the real head cut: ours (B_acc S u) vs Blender's Surface Deform, both
    against the mhclo-driven ground truth, for the short02 hair and the eyebrow, face units applied."""
    import bpy

    from accessory_truth import MAKEHUMAN, head_cut, unit_field
    from emotional_avatar.accessories import AccessoryFollower, read_mhclo, register_accessory
    from emotional_avatar.mesh import PolyMesh

    base = read_obj(BASE)
    head, base_index = head_cut(base)
    frame = sum(w * unit_field(n, base.n_vertices) for n, w in
                (("jawOpen", 0.7), ("browInnerUp", 1.0), ("mouthSmileLeft", 0.8), ("mouthSmileRight", 0.8)))
    rows = []
    for name in ("eyebrow001", "short02"):
        fit = read_mhclo(MAKEHUMAN / "accessories" / name / f"{name}.mhclo")
        mesh = read_obj(MAKEHUMAN / "accessories" / name / f"{name}.obj")
        truth = fit.apply(base.vertices)
        driven = fit.apply(base.vertices + frame) - truth
        accessory = PolyMesh(truth, mesh.loop_starts, mesh.loop_totals, mesh.corner_verts)
        reg = register_accessory(head, accessory, refine=False)          # placed exactly: isolate following
        follower = AccessoryFollower.from_registration(reg)
        u_face = frame[base_index]
        ours = follower.follow(u_face)
        times = []
        for _ in range(reps):
            t = time.perf_counter()
            follower.follow(u_face)
            times.append(time.perf_counter() - t)
        ours_err = np.linalg.norm(ours - driven, axis=1)
        # the live path: face handles -> accessory through the composed map B_acc S B_face (n_acc x 100)
        V = head.vertices
        front = np.flatnonzero(V[:, 2] > 0.55)
        face_basis = DeformationBasis().fit(head, front[farthest_points(V[front], 100)], fixed_radius=1.5)
        composed = follower.composed(face_basis)
        u_h = np.ascontiguousarray(u_face[face_basis.handles_], dtype=np.float32)
        composed_times = []
        for _ in range(reps):
            t = time.perf_counter()
            composed @ u_h
            composed_times.append(time.perf_counter() - t)

        bpy.ops.wm.read_factory_settings(use_empty=True)
        objects = {}
        for label, m, co in (("face", head, head.vertices), ("acc", accessory, truth)):
            me = bpy.data.meshes.new(label)
            me.from_pydata(co.tolist(), [], [p.tolist() for p in m.polygons()])
            objects[label] = bpy.data.objects.new(label, me)
            bpy.context.scene.collection.objects.link(objects[label])
        face, acc = objects["face"], objects["acc"]
        face.shape_key_add(name="Basis")
        key = face.shape_key_add(name="frame")
        key.data.foreach_set("co", (head.vertices + u_face).astype(np.float32).ravel())
        key.value = 0.0
        mod = acc.modifiers.new("surf", "SURFACE_DEFORM")
        mod.target = face
        bpy.context.view_layer.objects.active = acc
        with bpy.context.temp_override(object=acc, active_object=acc):
            bpy.ops.object.surfacedeform_bind(modifier=mod.name)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        depsgraph.update()
        blender_times = []
        for i in range(21):
            key.value = 1.0 if i % 2 == 0 else 0.999
            t = time.perf_counter()
            depsgraph.update()
            co = np.empty(accessory.n_vertices * 3, dtype=np.float32)
            acc.evaluated_get(depsgraph).data.vertices.foreach_get("co", co)
            blender_times.append(time.perf_counter() - t)
        key.value = 1.0
        depsgraph.update()
        co = np.empty(accessory.n_vertices * 3, dtype=np.float32)
        acc.evaluated_get(depsgraph).data.vertices.foreach_get("co", co)
        blender_err = np.linalg.norm(co.reshape(-1, 3) - truth - driven, axis=1)
        rows.append((name, accessory.n_vertices, float(np.median(times)), ours_err, float(np.median(blender_times)),
                     blender_err, bool(mod.is_bound), float(np.linalg.norm(driven, axis=1).max()),
                     float(np.median(composed_times)), reg.report["ld_points"]))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="+", default=list(SIZES), choices=list(SIZES))
    parser.add_argument("--no-blender", action="store_true")
    parser.add_argument("--no-follow", action="store_true", help="skip the accessory-following comparison")
    args = parser.parse_args()
    threads = os.environ.get("OMP_NUM_THREADS", "unset")
    print(f"threads: OMP_NUM_THREADS={threads}")
    base = read_obj(BASE)
    for size in args.sizes:
        mesh, handles, still, u_h = problem(base, size)
        basis, setup, frame, ours = time_ours(mesh, handles, still, u_h)
        t = basis.timings_
        print(f"[{size}] {mesh.n_vertices} vertices, {len(handles)} handles, {len(still)} still")
        print(f"  ours   set-up {setup:.2f} s (operator {t['operator']:.2f}, factorise {t['factorise']:.2f}, "
              f"basis solve {t['solve']:.2f}); per frame B @ u_H {1e3 * frame:.3f} ms "
              f"(B {basis.matrix_.nbytes / 1e6:.1f} MB float32)")
        igl_time, W = time_igl(mesh, handles, still, u_h)
        print(f"  libigl harmonic k=2 from scratch {1e3 * igl_time:.1f} ms/frame "
              f"({igl_time / frame:.0f}x ours); max |ours - igl| {np.abs(ours - W).max():.2e} "
              f"(handle motion {np.abs(u_h).max():.3f})")
        if not args.no_blender:
            lap_time, lap = time_blender_laplacian(mesh, handles, still, u_h)
            miss = np.linalg.norm(lap[handles] - u_h, axis=1)
            print(f"  Blender Laplacian Deform {1e3 * lap_time:.1f} ms/frame ({lap_time / frame:.0f}x ours); "
                  f"misses handles by mean {miss.mean():.4f} max {miss.max():.4f} (ours: "
                  f"{np.abs(ours[handles] - u_h).max():.1e}); max |Blender - ours| {np.abs(lap - ours).max():.4f}")
    if not (args.no_blender or args.no_follow):
        print_following()


def print_following() -> None:
    print("[follow] accessory on the 4.3k head cut, frame = 0.7 jawOpen + browInnerUp + 0.8 mouthSmileLeft/Right; "
          "error vs the mhclo-driven accessory")
    for name, n, t, err, bt, berr, bound, motion, ct, ld in time_following():
        print(f"  {name} ({n} vertices, {ld} LD, max motion {motion:.4f}): ours B_acc S u {1e3 * t:.3f} ms "
              f"(composed map from 100 face handles {1e3 * ct:.3f} ms), error mean {err.mean():.5f} "
              f"max {err.max():.5f}; Blender Surface Deform (bound={bound}) {1e3 * bt:.2f} ms (depsgraph), "
              f"error mean {berr.mean():.5f} max {berr.max():.5f}")


if __name__ == "__main__":
    main()
