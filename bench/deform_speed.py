"""Speed of the thin-shell basis at 4k-70k vertices, with fair anchors measured in the same run.

    .venv/blender45/bin/python bench/deform_speed.py [--sizes 4k 17k 50k 70k] [--no-blender] [--no-follow]
    .venv/blender45/bin/python bench/deform_speed.py --follow-only        # accessories: ours vs Surface Deform

Meshes, made by code: the MakeHuman head and neck cut from base.obj (4k), and cuts subdivided once (17k) or
twice (50k, 70k) by a linear quad split; 100 handles spread over the face (farthest-point sampling); a
0.15 dm band at the cut held still; ks = 0 (pure biharmonic), so that ours and libigl solve one problem.
Per size, in one process (one core when run by bench/run_all.py), each as a ratio to ours:
- ours: set-up (operator, factorisation, basis solve) and the per-frame product ``B @ u_H`` (float32);
- libigl with ``W`` precomputed (``igl.harmonic`` with identity boundary conditions: the same ``W = B``):
  per frame ``W @ u_H``, float64 as libigl returns it and cast to float32. It is the same product as ours,
  so the speed should match (float32 halves the bytes read);
- re-solving from scratch per frame (``igl.harmonic`` on the frame's handle motion): what the basis saves;
- in Blender (bpy module), per frame with the depsgraph evaluation for all three: ours (product, shape-key
  write, depsgraph), Laplacian Deform after its bind (anchors = handles + still band, moved by a shape
  key; it treats anchors as soft constraints and solves another problem, so its miss is printed), and
  Surface Deform after its bind (the mesh bound to its own coarse cut, which a shape key moves);
- the memory-bandwidth floor of one product: bytes of B / the measured single-core read bandwidth.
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
from emotional_avatar.deform import DeformationBasis, mesh_triangles  # noqa: E402
from emotional_avatar.mesh import read_obj  # noqa: E402
from meshes import subdivide, top_cut  # noqa: E402

BASE = ROOT.parent / "shared" / "data" / "meshes" / "makehuman" / "base" / "base.obj"
SIZES = {"4k": (4000, 0), "17k": (4300, 1), "50k": (3150, 2), "70k": (4400, 2)}   # vertices cut, subdivisions
FRAMES = 300                      # per-frame samples of the products
BLENDER_FRAMES = 40               # depsgraph evaluations (ours, Surface Deform)
SLOW_FRAMES = {"4k": 4, "17k": 3, "50k": 2, "70k": 2}    # Laplacian Deform, re-solving: seconds a frame at 17k+


def farthest_points(P: np.ndarray, count: int) -> np.ndarray:
    """Greedy farthest-point sample of ``count`` rows of ``P`` (deterministic: starts at row 0)."""
    chosen = [0]
    dist = np.linalg.norm(P - P[0], axis=1)
    for _ in range(count - 1):
        chosen.append(int(dist.argmax()))
        dist = np.minimum(dist, np.linalg.norm(P - P[chosen[-1]], axis=1))
    return np.array(chosen)


def problem(base, size: str, n_handles: int = 100):
    """Mesh, handle indices, still indices, one frame of handle displacements, and the coarse cut (a cage)."""
    keep, levels = SIZES[size]
    cage = mesh = top_cut(base, keep)
    for _ in range(levels):
        mesh = subdivide(mesh)
    V = mesh.vertices
    face = np.flatnonzero((V[:, 2] > 0.55) & (V[:, 1] > V[:, 1].min() + 0.4))
    handles = face[farthest_points(V[face], n_handles)]
    still = np.flatnonzero(V[:, 1] < V[:, 1].min() + 0.15)
    return mesh, handles, still, smooth_motion(V[handles]), cage


def smooth_motion(P: np.ndarray) -> np.ndarray:
    """An expression-like displacement (neighbouring points move alike), up to ~0.05 dm, of points ``P``."""
    P = P - P.mean(axis=0)
    return 0.05 * np.stack([np.sin(2 * P[:, 0] + 1), np.cos(1.5 * P[:, 1]) * np.sin(P[:, 0]),
                            np.sin(2 * P[:, 2] + P[:, 0])], axis=1)


def per_call(fn, reps: int) -> np.ndarray:
    """Milliseconds of each of ``reps`` calls of ``fn(i)`` (after one untimed call)."""
    fn(-1)
    out = np.empty(reps)
    for i in range(reps):
        t = time.perf_counter()
        fn(i)
        out[i] = time.perf_counter() - t
    return out * 1e3


def time_ours(mesh, handles, still, u_h):
    """(basis, set-up seconds, per-frame ms of ``B @ u_H``, the frame's displacements)."""
    t0 = time.perf_counter()
    basis = DeformationBasis(ks=0.0, kb=1.0).fit(mesh, handles, fixed=still)
    setup = time.perf_counter() - t0
    u32 = u_h.astype(np.float32)
    out = np.zeros((mesh.n_vertices, 3), dtype=np.float32)
    ms = per_call(lambda i: basis.apply(u32, out=out), FRAMES)
    return basis, setup, ms, out.copy()


def igl_precomputed(mesh, handles, still):
    """libigl's weights ``W (n, h) float64`` for unit motion of each handle (still band 0), and the seconds."""
    import igl

    V, F = mesh.vertices, mesh_triangles(mesh)
    b = np.concatenate([handles, still])
    bc = np.zeros((len(b), len(handles)))
    bc[np.arange(len(handles)), np.arange(len(handles))] = 1.0
    t = time.perf_counter()
    W = igl.harmonic(V, F, b, bc, 2)
    return np.ascontiguousarray(W), time.perf_counter() - t


def time_resolve(mesh, handles, still, u_h, reps: int) -> np.ndarray:
    """Milliseconds per frame of re-solving from scratch: ``igl.harmonic`` on this frame's motion."""
    import igl

    V, F = mesh.vertices, mesh_triangles(mesh)
    b = np.concatenate([handles, still])
    bc = np.concatenate([u_h, np.zeros((len(still), 3))])
    out = np.empty(reps)
    for i in range(reps):
        t = time.perf_counter()
        igl.harmonic(V, F, b, bc, 2)
        out[i] = time.perf_counter() - t
    return out * 1e3


def read_bandwidth(megabytes: int = 256, reps: int = 5) -> float:
    """Bytes per second one core reads from memory: the best of ``reps`` sums over an array of ``megabytes``."""
    x = np.ones(megabytes * 2**20 // 4, dtype=np.float32)
    x.sum()
    best = min(timed_once(x.sum) for _ in range(reps))
    return x.nbytes / best


def timed_once(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


# -- Blender (bpy module) ---------------------------------------------------------------------------------
def blender_object(mesh, name: str):
    """A new object of ``mesh`` in the (emptied) scene, with a Basis shape key."""
    import bpy

    me = bpy.data.meshes.new(name)
    me.from_pydata(mesh.vertices.tolist(), [], [p.tolist() for p in mesh.polygons()])
    obj = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(obj)
    obj.shape_key_add(name="Basis")
    return obj


def toggled_frames(key, reps: int) -> np.ndarray:
    """Milliseconds of ``reps`` depsgraph evaluations, each after moving ``key`` (values 1 / 0.999)."""
    import bpy

    depsgraph = bpy.context.evaluated_depsgraph_get()

    def frame(i):
        key.value = 1.0 if i % 2 == 0 else 0.999
        depsgraph.update()
    return per_call(frame, reps)


def time_blender_ours(mesh, basis, u_h, reps: int) -> np.ndarray:
    """Ours as live mode runs it: ``B @ u_H``, the live shape key's points written, depsgraph evaluated (ms)."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    obj = blender_object(mesh, "ours")
    key = obj.shape_key_add(name="live")
    key.value = 1.0
    rest = mesh.vertices.astype(np.float32)
    live = np.empty_like(rest)
    u32 = [u_h.astype(np.float32), 0.999 * u_h.astype(np.float32)]
    depsgraph = bpy.context.evaluated_depsgraph_get()

    def frame(i):
        np.add(rest, basis.apply(u32[i % 2]), out=live)
        key.points.foreach_set("co", live.ravel())
        obj.data.update_tag()
        depsgraph.update()
    return per_call(frame, reps)


def time_blender_laplacian(mesh, handles, still, u_h, reps: int):
    """Laplacian Deform after its bind: ms per depsgraph evaluation, and the evaluated displacements."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    obj = blender_object(mesh, "laplacian")
    bpy.context.view_layer.objects.active = obj
    group = obj.vertex_groups.new(name="anchors")
    group.add(np.concatenate([handles, still]).tolist(), 1.0, "REPLACE")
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
    ms = toggled_frames(key, reps)
    key.value = 1.0
    return ms, evaluated_displacement(obj, mesh)


def time_blender_surface(mesh, cage, reps: int) -> np.ndarray:
    """Surface Deform after its bind: ``mesh`` bound to ``cage``, a shape key moving the cage; ms per evaluation."""
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    target = blender_object(cage, "cage")
    key = target.shape_key_add(name="frame")
    key.data.foreach_set("co", (cage.vertices + smooth_motion(cage.vertices)).astype(np.float32).ravel())
    key.value = 0.0
    obj = blender_object(mesh, "surface")
    mod = obj.modifiers.new("surf", "SURFACE_DEFORM")
    mod.target = target
    bpy.context.view_layer.objects.active = obj
    with bpy.context.temp_override(object=obj, active_object=obj):
        bpy.ops.object.surfacedeform_bind(modifier=mod.name)
    if not mod.is_bound:
        raise RuntimeError("Surface Deform did not bind")
    return toggled_frames(key, reps)


def evaluated_displacement(obj, mesh) -> np.ndarray:
    import bpy

    depsgraph = bpy.context.evaluated_depsgraph_get()
    depsgraph.update()
    positions = np.empty(mesh.n_vertices * 3, dtype=np.float32)
    obj.evaluated_get(depsgraph).data.vertices.foreach_get("co", positions)
    return positions.reshape(-1, 3) - mesh.vertices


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


def med(ms: np.ndarray) -> float:
    return float(np.median(ms))


def measure_size(base, size: str, blender: bool, bandwidth: float) -> None:
    """Every figure of one mesh size: printed, and handed to run_all with its ratio to ours."""
    mesh, handles, still, u_h, cage = problem(base, size)
    n = mesh.n_vertices
    basis, setup, ours, displaced = time_ours(mesh, handles, still, u_h)
    t = basis.timings_
    print(f"[{size}] {n} vertices, {len(handles)} handles, {len(still)} still; B {basis.matrix_.nbytes / 1e6:.1f} MB")
    print(f"  ours   set-up {setup:.2f} s (operator {t['operator']:.2f}, factorise {t['factorise']:.2f}, "
          f"basis solve {t['solve']:.2f}); per frame B @ u_H {med(ours):.3f} ms")
    rec = f"{size} head ({n} vertices, 100 handles)"
    figures.value(f"{size}_vertices", n, "vertices", f"vertices of the {size} mesh")
    figures.value(f"{size}_setup_s", setup, "s", f"ours: set-up of the basis (cotangent operator, factorisation, "
                  f"basis solve), {rec}")
    figures.samples(f"{size}_frame_ms", ours, "ms", f"ours: one B @ u_H product (float32), {rec}")
    floor = basis.matrix_.nbytes / bandwidth * 1e3
    figures.value(f"{size}_floor_ms", floor, "ms", f"memory-bandwidth floor of one product: bytes of B "
                  f"({basis.matrix_.nbytes / 1e6:.1f} MB float32) / measured single-core read bandwidth")
    figures.value(f"{size}_ratio_floor", med(ours) / floor, "x", "ours per frame / the bandwidth floor")
    print(f"  bandwidth floor {floor:.3f} ms ({bandwidth / 1e9:.1f} GB/s read); ours at {med(ours) / floor:.1f}x it")

    W, w_setup = igl_precomputed(mesh, handles, still)
    W32, u32 = W.astype(np.float32), u_h.astype(np.float32)
    w64 = per_call(lambda i: W @ u_h, FRAMES)
    w32 = per_call(lambda i: W32 @ u32, FRAMES)
    agree = float(np.abs(W @ u_h - displaced).max())
    figures.value(f"{size}_igl_precompute_s", w_setup, "s", f"libigl: igl.harmonic(k=2) for W, once, {rec}")
    figures.samples(f"{size}_igl_W_frame_ms", w64, "ms", f"libigl with W precomputed: W @ u_H, float64 as libigl "
                    f"returns it, {rec}")
    figures.samples(f"{size}_igl_W32_frame_ms", w32, "ms", f"as igl_W_frame_ms with W cast to float32, {rec}")
    figures.value(f"{size}_ratio_igl_W", med(w64) / med(ours), "x", "libigl W @ u_H (float64) / ours per frame")
    figures.value(f"{size}_ratio_igl_W32", med(w32) / med(ours), "x", "libigl W @ u_H (float32) / ours per frame")
    print(f"  libigl W precomputed ({w_setup:.2f} s): W @ u_H {med(w64):.3f} ms float64 ({med(w64) / med(ours):.2f}x "
          f"ours), {med(w32):.3f} ms float32 ({med(w32) / med(ours):.2f}x); max |W u - B u| {agree:.1e}")
    del W, W32

    resolve = time_resolve(mesh, handles, still, u_h, SLOW_FRAMES[size])
    figures.samples(f"{size}_resolve_frame_ms", resolve, "ms", f"re-solving from scratch each frame: igl.harmonic "
                    f"(k=2) on the frame's handle motion (operator, factorisation, solve), {rec}")
    figures.value(f"{size}_ratio_resolve", med(resolve) / med(ours), "x", "re-solving from scratch / ours per frame")
    print(f"  re-solve from scratch (igl.harmonic per frame) {med(resolve):.0f} ms ({med(resolve) / med(ours):.0f}x)")
    if blender:
        measure_blender(size, rec, mesh, basis, handles, still, u_h, cage, displaced)


def measure_blender(size, rec, mesh, basis, handles, still, u_h, cage, displaced) -> None:
    """Ours, Laplacian Deform and Surface Deform per frame in the bpy module, the depsgraph for each."""
    ours = time_blender_ours(mesh, basis, u_h, BLENDER_FRAMES)
    figures.samples(f"{size}_blender_ours_frame_ms", ours, "ms", f"ours in Blender: B @ u_H + the live shape key's "
                    f"points written + depsgraph evaluation, {rec}")
    lap, lap_u = time_blender_laplacian(mesh, handles, still, u_h, SLOW_FRAMES[size])
    miss = np.linalg.norm(lap_u[handles] - u_h, axis=1)
    figures.samples(f"{size}_laplacian_frame_ms", lap, "ms", f"Blender's Laplacian Deform after its bind: a shape key "
                    f"moves the anchors, depsgraph evaluation, {rec}")
    figures.value(f"{size}_ratio_laplacian", med(lap) / med(ours), "x", "Laplacian Deform / ours in Blender, "
                  "per frame with the depsgraph for both")
    surf = time_blender_surface(mesh, cage, BLENDER_FRAMES)
    figures.samples(f"{size}_surface_frame_ms", surf, "ms", f"Blender's Surface Deform after its bind: the mesh bound "
                    f"to its {cage.n_vertices}-vertex cut, a shape key moving that, depsgraph evaluation, {rec}")
    figures.value(f"{size}_ratio_surface", med(surf) / med(ours), "x", "Surface Deform / ours in Blender, per frame "
                  "with the depsgraph for both")
    print(f"  in Blender, depsgraph included: ours {med(ours):.2f} ms; Laplacian Deform {med(lap):.1f} ms "
          f"({med(lap) / med(ours):.0f}x; misses handles by mean {miss.mean():.4f} max {miss.max():.4f}, "
          f"max |Blender - ours| {np.abs(lap_u - displaced).max():.4f}); Surface Deform {med(surf):.2f} ms "
          f"({med(surf) / med(ours):.1f}x)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="+", default=list(SIZES), choices=list(SIZES))
    parser.add_argument("--no-blender", action="store_true")
    parser.add_argument("--no-follow", action="store_true", help="skip the accessory-following comparison")
    parser.add_argument("--follow-only", action="store_true", help="only the accessory-following comparison")
    args = parser.parse_args()
    print(f"threads: OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}, "
          f"affinity {sorted(os.sched_getaffinity(0))}")
    if not args.follow_only:
        bandwidth = read_bandwidth()
        figures.value("read_bandwidth_GBps", bandwidth / 1e9, "GB/s", "single-core read bandwidth: best of 5 sums "
                      "over a 256 MB float32 array")
        base = read_obj(BASE)
        for size in args.sizes:
            measure_size(base, size, not args.no_blender, bandwidth)
    if args.follow_only or not (args.no_blender or args.no_follow):
        print_following()


def print_following() -> None:
    print("[follow] accessory on the 4.3k head cut, frame = 0.7 jawOpen + browInnerUp + 0.8 mouthSmileLeft/Right; "
          "error vs the mhclo-driven accessory")
    for name, n, t, err, bt, berr, bound, motion, ct, ld in time_following():
        figures.value(f"{name}_ours_ms", 1e3 * t, "ms", f"ours: B_acc S u for the {name} accessory ({n} vertices) "
                      "on the 4.3k head cut, median of 200")
        figures.value(f"{name}_composed_ms", 1e3 * ct, "ms", f"ours as live mode runs it: the composed map "
                      f"B_acc S B from the 100 face handles to the {name} accessory, median of 200")
        figures.value(f"{name}_surface_ms", 1e3 * bt, "ms", f"Surface Deform after its bind, {name} on the head cut, "
                      "depsgraph evaluation, median of 20")
        figures.value(f"{name}_ours_error_mean", err.mean(), "dm", f"ours against the mhclo-driven {name}")
        figures.value(f"{name}_surface_error_mean", berr.mean(), "dm", f"Surface Deform against the mhclo-driven {name}")
        print(f"  {name} ({n} vertices, {ld} LD, max motion {motion:.4f}): ours B_acc S u {1e3 * t:.3f} ms "
              f"(composed map from 100 face handles {1e3 * ct:.3f} ms), error mean {err.mean():.5f} "
              f"max {err.max():.5f}; Blender Surface Deform (bound={bound}) {1e3 * bt:.2f} ms (depsgraph), "
              f"error mean {berr.mean():.5f} max {berr.max():.5f}")


if __name__ == "__main__":
    main()
