"""Registration from a rough placement, exact MakeHuman import and rigid props, against the .mhclo truth.

    OMP_NUM_THREADS=1 python bench/accessory_registration.py [--runs 10] [--seed 0] [--heads default,foreign]
        [--proxies eyebrow001,short02,ponytail01] [--diagnose]

For each MakeHuman proxy in ../shared (eyebrow001, short02, ponytail01) the truth is where its .mhclo
puts it on the head. The proxy starts there, moved as a user's rough placement would be (a rotation of
4 deg about a random axis, a scale of 1 +- 3 %, a shift of 2 % of the head's height in a random
direction, all about its centroid), and is registered without ST points. Errors are distances to the
truth over all of the proxy's vertices, in % of the head's height (its vertical extent).
The heads: the default avatar, and a foreign one made by code from it (reshaped, in centimetres, moved,
every triangle split in four: another topology, so the .mhclo import falls back to registration).
A code-built pair of glasses is bound rigidly and posed by every face unit.

``--diagnose`` also registers each proxy starting from its truth (no perturbation) and tells where the
error comes from: how far the fit moves away from the truth (split into scale, rotation and shift), how far
apart the registrations from the different perturbations end (``spread``: 0 means the error does not depend
on the start but is where the fit's objective has its minimum), and, at the truth and at the fit, the
share of the proxy's vertices under the skin and within 0.1 % of the head's height of it.

The printed figures are also handed to run_all (``bench/figures.py``; deterministic for a seed, run once).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import figures  # noqa: E402

from emotional_avatar.accessories import Similarity, register_accessory  # noqa: E402
from emotional_avatar.accessories.makehuman import base_positions, read_asset  # noqa: E402
from emotional_avatar.mesh import PolyMesh, read_obj  # noqa: E402

MAKEHUMAN = ROOT.parent / "shared" / "data" / "meshes" / "makehuman"
PROXIES = ("eyebrow001", "short02", "ponytail01")
CM_PER_DM = 10.0
FOREIGN_SHIFT = np.array([3.0, -60.0, 2.0])      # cm


def head_height(V: np.ndarray) -> float:
    """The head's height: its vertical (Y) extent."""
    return float(np.ptp(V[:, 1]))


def perturbation(rng, centre: np.ndarray, height: float, degrees=4.0, scale=0.03, shift=0.02) -> Similarity:
    """A rough placement's error: rotation of ``degrees`` about a random axis, scale 1 +- ``scale``,
    a shift of ``shift`` head heights in a random direction, about ``centre``."""
    axis = rng.normal(size=3)
    direction = rng.normal(size=3)
    rot = Rotation.from_rotvec(axis / np.linalg.norm(axis) * np.deg2rad(degrees)).as_matrix()
    s = 1.0 + scale * rng.choice([-1.0, 1.0])
    move = shift * height * direction / np.linalg.norm(direction)
    return Similarity(s, rot, centre - s * rot @ centre + move)


def warp(V: np.ndarray) -> np.ndarray:
    """The foreign head's shape from the default one (dm in, cm out): wider, shorter, a fuller crown
    and a longer nose region, then centimetres and moved."""
    x, y, z = V.T
    crown = 0.06 * np.exp(-((y - 8.2) ** 2) / 0.3)
    W = np.stack([1.07 * x, 5.75 + 0.95 * (y - 5.75) + crown, 1.03 * z + 0.03 * np.exp(-((y - 7.0) ** 2) / 0.2)], 1)
    return W * CM_PER_DM + FOREIGN_SHIFT


def split_in_four(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each triangle of ``F (m, 3)`` into four at its edge midpoints (the same surface, another topology)."""
    edges = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    mid = len(V) + inverse.ravel().reshape(3, -1).T                    # (m, 3) midpoints of edges 01, 12, 20
    V2 = np.concatenate([V, 0.5 * (V[unique[:, 0]] + V[unique[:, 1]])])
    a, b, c = F.T
    m01, m12, m20 = mid.T
    F2 = np.concatenate([np.stack(t, 1) for t in ((a, m01, m20), (m01, b, m12), (m20, m12, c), (m01, m12, m20))])
    return V2, F2


def triangle_mesh(V: np.ndarray, F: np.ndarray) -> PolyMesh:
    n = len(F)
    return PolyMesh(V, np.arange(n) * 3, np.full(n, 3), F.ravel())


def heads():
    """``{name: (face PolyMesh, base positions (N, 3) of the .mhclo truth)}`` for both heads."""
    from emotional_avatar.avatar.default import load_default_avatar
    from emotional_avatar.deform import mesh_triangles

    avatar = load_default_avatar()
    base = read_obj(MAKEHUMAN / "base" / "base.obj").vertices
    default_positions = base_positions(avatar.head.vertices, avatar.base_index, base)
    warped = warp(avatar.head.vertices)
    V, F = split_in_four(warped, mesh_triangles(avatar.head))
    foreign_positions = base_positions(warped, avatar.base_index, base * CM_PER_DM + FOREIGN_SHIFT)
    foreign_positions[avatar.base_index] = warped
    return {"default": (avatar.head, default_positions), "foreign": (triangle_mesh(V, F), foreign_positions)}


def _tube(path: np.ndarray, radius: float, sides: int = 6, closed: bool = False) -> tuple[np.ndarray, list]:
    """A tube of ``sides`` around the polyline ``path (k, 3)``: (vertices, quads)."""
    k = len(path)
    tangent = np.gradient(path, axis=0) if not closed else np.roll(path, -1, 0) - np.roll(path, 1, 0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    helper = np.where(np.abs(tangent[:, [1]]) < 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
    u = np.cross(tangent, helper)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(tangent, u)
    angle = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = radius * (np.cos(angle)[None, :, None] * u[:, None] + np.sin(angle)[None, :, None] * v[:, None])
    V = (path[:, None] + ring).reshape(-1, 3)
    quads = [(i * sides + j, i * sides + (j + 1) % sides, ((i + 1) % k) * sides + (j + 1) % sides,
              ((i + 1) % k) * sides + j) for i in range(k if closed else k - 1) for j in range(sides)]
    return V, quads


def glasses(face: PolyMesh, eye_centres: np.ndarray) -> PolyMesh:
    """A pair of glasses built for ``face`` (core frame): two rims, a bridge, two nose pads resting on the
    nose and two temples whose tips rest on the head above the ears. Eye centres ``(2, 3)``."""
    from emotional_avatar.accessories import Surface
    from emotional_avatar.deform import mesh_triangles

    surface = Surface(face.vertices, mesh_triangles(face))
    size = float(np.linalg.norm(eye_centres[0] - eye_centres[1]))      # between the eyes
    front = eye_centres[:, 2].max() + 0.55 * size
    parts, pieces = [], []
    angle = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    for centre in eye_centres:
        rim = np.stack([centre[0] + 0.42 * size * np.cos(angle), centre[1] + 0.3 * size * np.sin(angle),
                        np.full(24, front)], 1)
        pieces.append(_tube(rim, 0.02 * size, closed=True))
    mid_x = eye_centres[:, 0].mean()
    inner = np.sort(eye_centres[:, 0])
    bridge = np.stack([np.linspace(inner[0] + 0.42 * size, inner[1] - 0.42 * size, 6),
                       np.full(6, eye_centres[0, 1] + 0.08 * size), np.full(6, front + 0.02 * size)], 1)
    pieces.append(_tube(bridge, 0.02 * size))
    for side in (-1.0, 1.0):
        # a nose pad: a small patch laid onto the skin of the nose's side
        aim = np.array([mid_x + side * 0.16 * size, eye_centres[0, 1] - 0.12 * size, front])
        grid = aim + np.array([[0, dy, dz] for dy in (-0.06, 0.0, 0.06) for dz in (-0.05, 0.0, 0.05)]) * size
        pad = surface.closest(grid).point
        pieces.append((pad, [(0, 1, 4, 3), (1, 2, 5, 4), (3, 4, 7, 6), (4, 5, 8, 7)]))
        # a temple: from the rim's outer edge back to a tip resting on the head above the ear
        outer = eye_centres[np.argmax(side * eye_centres[:, 0])]
        tip_aim = np.array([outer[0] + side * 0.9 * size, outer[1] + 0.05 * size, outer[2] - 1.6 * size])
        tip = surface.closest(tip_aim[None]).point[0]
        start = np.array([outer[0] + side * 0.42 * size, outer[1], front])
        path = np.linspace(start, tip, 10)
        path[:-1, 0] += side * 0.08 * size * np.sin(np.linspace(0, np.pi, 10))[:-1]   # clear the temples of the head
        pieces.append(_tube(path, 0.02 * size, sides=4))
        pieces[-1][0][-4:] = tip                                        # the tip closes on the skin point
    for V, quads in pieces:
        parts.append((V, quads))
    offsets = np.cumsum([0] + [len(V) for V, _ in parts])
    vertices = np.concatenate([V for V, _ in parts])
    quads = np.array([[i + o for i in q] for (V, qs), o in zip(parts, offsets) for q in qs], dtype=np.int64)
    return PolyMesh(vertices, np.arange(len(quads)) * 4, np.full(len(quads), 4), quads.ravel())


def rough_start(asset, face: PolyMesh, base_rest: np.ndarray) -> np.ndarray:
    """Where the import's fallback starts an asset on a foreign face: its .mhclo fit to base.obj, moved by
    the landmark similarity (base head -> face)."""
    from emotional_avatar.accessories.makehuman import rough_placement

    return rough_placement(asset, face, base_rest).apply(asset.fit.apply(base_rest))


def registration_rows(face: PolyMesh, positions: np.ndarray, runs: int, seed: int, proxies=PROXIES) -> list[dict]:
    """Per proxy and run: start and registered errors (% of head height), convergence, seconds."""
    height = head_height(face.vertices)
    rows = []
    for name in proxies:
        asset = read_asset(MAKEHUMAN / "accessories" / name / f"{name}.mhclo")
        truth = asset.fit.apply(positions)
        rng = np.random.default_rng(seed)
        for run in range(runs):
            start = perturbation(rng, truth.mean(axis=0), height).apply(truth)
            accessory = PolyMesh(start, asset.mesh.loop_starts, asset.mesh.loop_totals, asset.mesh.corner_verts)
            t0 = time.perf_counter()
            reg = register_accessory(face, accessory, name=name)
            seconds = time.perf_counter() - t0
            err = np.linalg.norm(reg.vertices - truth, axis=1) / height * 100
            sim_err = np.linalg.norm(reg.aligned - truth, axis=1) / height * 100
            first = reg.vertices if run == 0 else first      # the spread: how far from the first run's fit
            rows.append({"proxy": name, "run": run, "seconds": seconds,
                         "spread": float((np.linalg.norm(reg.vertices - first, axis=1) / height * 100).mean()),
                         "start": float((np.linalg.norm(start - truth, axis=1) / height * 100).mean()),
                         "mean": float(err.mean()), "worst": float(err.max()),
                         "similarity_mean": float(sim_err.mean()), "converged": reg.report["converged"],
                         "gap_mean": reg.report["gap_mean"] / height * 100,
                         "gap_worst": reg.report["gap_worst"] / height * 100,
                         "penetration": reg.report["penetration"] / height * 100})
    return rows


def summary(rows: list[dict]) -> dict:
    """Per proxy: the averages over runs of the mean and worst errors (the issue's figures)."""
    out = {}
    for name in dict.fromkeys(r["proxy"] for r in rows):
        own = [r for r in rows if r["proxy"] == name]
        out[name] = {key: float(np.mean([r[key] for r in own]))
                     for key in ("start", "similarity_mean", "mean", "worst", "gap_mean", "gap_worst",
                                 "penetration", "seconds")}
        out[name]["worst_of_worst"] = float(max(r["worst"] for r in own))
        out[name]["spread"] = float(max(r["spread"] for r in own))
        out[name]["converged"] = sum(r["converged"] for r in own)
        out[name]["runs"] = len(own)
    return out


def diagnose_rows(face: PolyMesh, positions: np.ndarray, proxies=PROXIES) -> list[dict]:
    """Per proxy, registered from its truth: the fit's drift from the truth (% of head height) as scale,
    rotation (degrees) and shift of the centroid, and the shares of vertices under / within 0.1 % of the
    skin at the truth and at the fit (closest points on the face's open boundary left out)."""
    from emotional_avatar.accessories import Surface
    from emotional_avatar.accessories.contact_fit import open_boundary_triangles
    from emotional_avatar.deform import mesh_triangles

    height = head_height(face.vertices)
    surface = Surface(face.vertices, mesh_triangles(face))
    cut = open_boundary_triangles(surface.F)

    def shares(X):
        hit = surface.closest(X)
        h = hit.signed_distance[~cut[hit.triangle]] / height * 100
        return float(np.mean(h < 0)), float(np.mean(np.abs(h) < 0.1))

    rows = []
    for name in proxies:
        asset = read_asset(MAKEHUMAN / "accessories" / name / f"{name}.mhclo")
        truth = asset.fit.apply(positions)
        accessory = PolyMesh(truth, asset.mesh.loop_starts, asset.mesh.loop_totals, asset.mesh.corner_verts)
        reg = register_accessory(face, accessory, name=name)
        err = np.linalg.norm(reg.vertices - truth, axis=1) / height * 100
        centre = truth.mean(axis=0)
        rows.append({"proxy": name, "mean": float(err.mean()), "worst": float(err.max()),
                     "scale": reg.similarity.scale - 1.0,
                     "degrees": float(np.rad2deg(Rotation.from_matrix(reg.similarity.rotation).magnitude())),
                     "shift": float(np.linalg.norm(reg.similarity.apply(centre[None])[0] - centre) / height * 100),
                     "truth": shares(truth), "fit": shares(reg.vertices)})
    return rows


def import_rows(face: PolyMesh, positions: np.ndarray, base: PolyMesh) -> list[dict]:
    """Each proxy through the .mhclo import on ``face``: worst distance to its .mhclo placement (% of height)."""
    from emotional_avatar.accessories.makehuman import fit_asset, makehuman_index
    from emotional_avatar.assets.paths import data_dir

    index = makehuman_index(face, MAKEHUMAN / "base" / "base.obj", data_dir() / "avatar" / "default_head.npz")
    rows = []
    for name in (*PROXIES, "eyelashes01"):
        asset = read_asset(MAKEHUMAN / "accessories" / name / f"{name}.mhclo")
        reg = fit_asset(face, asset, base, index)
        err = np.linalg.norm(reg.vertices - asset.fit.apply(positions), axis=1) / head_height(face.vertices) * 100
        rows.append({"proxy": name, "placement": reg.report["placement"], "mean": float(err.mean()),
                     "worst": float(err.max())})
    return rows


def rigid_rows(face: PolyMesh, eyes: np.ndarray, keys: dict) -> dict:
    """The glasses bound rigidly, posed by every key: worst change of any vertex-to-vertex distance and worst
    distance of a contact point (pads, tips) from the posed skin, both in mesh units."""
    from scipy.spatial.distance import pdist

    from emotional_avatar.accessories import Surface
    from emotional_avatar.deform import mesh_triangles

    reg = register_accessory(face, glasses(face, eyes), refine=False, motion="rigid", name="glasses")
    follower, rest, tris = reg.follower(), pdist(reg.vertices), mesh_triangles(face)
    contacts = reg.binding.accessory_vertices
    shape = pad = 0.0
    for u in keys.values():
        posed = reg.vertices + follower.shape_key(u).astype(np.float64)
        shape = max(shape, float(np.abs(pdist(posed) - rest).max()))
        pad = max(pad, float(np.abs(Surface(face.vertices + u, tris).closest(posed[contacts]).signed_distance).max()))
    return {"keys": len(keys), "contacts": len(contacts), "shape": shape, "pad": pad}


def default_keys() -> dict:
    """The default avatar's 52 face units and its EA expression keys (made as set-up makes them)."""
    from emotional_avatar.animation.defaults import expression_library
    from emotional_avatar.animation.patterns import avatar_patterns, shape_key_offsets
    from emotional_avatar.animation.rig import AvatarRig
    from emotional_avatar.avatar.default import load_default_avatar
    from emotional_avatar.deform import fixed_by_distance, mesh_triangles
    from emotional_avatar.templates.avatar import default_handle_vertices

    avatar = load_default_avatar()
    head = avatar.head
    keys = {name: avatar.face_unit_dense(name) for name in avatar.face_units}
    handles = default_handle_vertices(head.n_vertices)
    fixed = fixed_by_distance(head.vertices, mesh_triangles(head), handles, 0.9 * np.ptp(head.vertices[handles, 1]))
    rig = AvatarRig.create(head, handles, np.setdiff1d(fixed, handles))
    offsets = shape_key_offsets(rig.fit_basis(head), avatar_patterns(expression_library(), rig.handle_positions(head)))
    keys.update({name: np.asarray(u, dtype=np.float64) for name, u in offsets.items()})
    return keys


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--heads", default="default,foreign")
    parser.add_argument("--proxies", default=",".join(PROXIES))
    parser.add_argument("--diagnose", action="store_true", help="also register from the truth (see above)")
    args = parser.parse_args()
    made = heads()
    from emotional_avatar.avatar.default import load_default_avatar

    base = read_obj(MAKEHUMAN / "base" / "base.obj")
    for head in args.heads.split(","):
        for row in import_rows(*made[head], base):
            print(f"import on the {head} head: {row['proxy']:11s} {row['placement']:12s} mean {row['mean']:.5f}% "
                  f"worst {row['worst']:.5f}% of head height", flush=True)
            what = (f"{row['proxy']}.mhclo imported on the {head} head (placement: {row['placement']}): distance of "
                    "its vertices from the .mhclo placement")
            figures.value(f"import_{head}_{row['proxy']}_mean_pct", row["mean"], "% head height", f"{what}, mean")
            figures.value(f"import_{head}_{row['proxy']}_worst_pct", row["worst"], "% head height", f"{what}, worst")
    avatar = load_default_avatar()
    face = avatar.head
    rigid = rigid_rows(face, avatar.eye_centres, default_keys())
    print(f"rigid glasses on the default head through {rigid['keys']} keys: {rigid['contacts']} contact points, "
          f"worst distance change {rigid['shape']:.2e}, worst contact-to-skin {rigid['pad']:.5f} "
          f"({100 * rigid['pad'] / head_height(face.vertices):.3f}% of head height)", flush=True)
    what = f"code-built glasses bound rigidly on the default head, posed by each of its {rigid['keys']} keys"
    figures.value("glasses_keys", rigid["keys"], "keys", f"{what}: keys (52 face units and the EA expression keys)")
    figures.value("glasses_contacts", rigid["contacts"], "vertices", f"{what}: contact points (pads, temple tips)")
    figures.value("glasses_distance_change", rigid["shape"], "dm", f"{what}: worst change of any vertex-to-vertex "
                  "distance (0: rigid)")
    figures.value("glasses_contact_to_skin_pct", 100 * rigid["pad"] / head_height(face.vertices), "% head height",
                  f"{what}: worst distance of a contact point from the posed skin")
    if args.runs == 0:
        return
    for head in args.heads.split(","):
        face, positions = made[head]
        print(f"{head} head: {face.n_vertices} vertices, height {head_height(face.vertices):.3f}; "
              f"% of head height, averaged over {args.runs} perturbations")
        table = summary(registration_rows(face, positions, args.runs, args.seed, args.proxies.split(",")))
        for name, s in table.items():
            print(f"  {name:11s} start {s['start']:.2f}  similarity {s['similarity_mean']:.2f}  registered mean "
                  f"{s['mean']:.2f} worst {s['worst']:.2f} (worst run {s['worst_of_worst']:.2f})  converged "
                  f"{s['converged']}/{s['runs']}  gap {s['gap_mean']:.3f}/{s['gap_worst']:.3f}  penetration "
                  f"{s['penetration']:.3f}  spread {s['spread']:.4f}  {s['seconds']:.1f} s", flush=True)
            what = (f"{name} on the {head} head from {s['runs']} rough placements (4 deg, scale 1 +- 3 %, shift 2 % of "
                    f"the head's height; seed {args.seed}), registered without ST points; % of the head's height")
            for key, label in (("start", "mean distance of the start from the .mhclo truth, averaged over the runs"),
                               ("similarity_mean", "mean distance after the similarity fit alone, averaged"),
                               ("mean", "mean distance of the registered vertices from the truth, averaged"),
                               ("worst", "worst vertex distance from the truth, averaged over the runs"),
                               ("worst_of_worst", "worst vertex distance in any run"),
                               ("gap_mean", "the fit report's mean gap of the contact layer, averaged"),
                               ("penetration", "the fit report's penetration, averaged"),
                               ("spread", "largest mean distance of a run's fit from the first run's")):
                figures.value(f"{head}_{name}_{key}_pct", s[key], "% head height", f"{what}: {label}")
            figures.value(f"{head}_{name}_converged", s["converged"], "runs", f"{what}: runs reported converged, "
                          f"of {s['runs']}")
            figures.value(f"{head}_{name}_seconds", s["seconds"], "s", f"{what}: mean wall time of one "
                          "register_accessory, not pinned")
        if args.diagnose:
            for d in diagnose_rows(face, positions, args.proxies.split(",")):
                print(f"  {d['proxy']:11s} from its truth: registered mean {d['mean']:.2f} worst {d['worst']:.2f}  "
                      f"scale {100 * d['scale']:+.2f}%  rotation {d['degrees']:.2f} deg  shift {d['shift']:.2f}  "
                      f"under the skin {100 * d['truth'][0]:.1f}% -> {100 * d['fit'][0]:.1f}% of vertices, "
                      f"within 0.1 {100 * d['truth'][1]:.1f}% -> {100 * d['fit'][1]:.1f}%", flush=True)


if __name__ == "__main__":
    main()
