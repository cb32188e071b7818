"""Accessory registration and following against MakeHuman's own .mhclo fits (ground truth); prints a table.

    OMP_NUM_THREADS=1 python bench/accessory_truth.py [--seed 0]

Each accessory starts from its .mhclo fit on base.obj, displaced by a random similarity (4 deg,
+-5 % scale, 0.1 dm shift) and 0.002 dm noise, is registered on the head-and-neck cut (8 ST points:
accessory vertices near the skin, paired with the skin point a user would click, the closest
point to where the vertex truly belongs), then follows face units; compared with the .mhclo fit
driven by the same face units. Units: decimetres (base.obj); head size = bounding-box diagonal.
The figures are also handed to run_all (``bench/figures.py``; deterministic for a seed, so run once):
registration errors per accessory and rule, and for following the worst over the face units.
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

from emotional_avatar.accessories import (AccessoryFollower, Similarity, Surface, read_mhclo,  # noqa: E402
                                          register_accessory)
from emotional_avatar.accessories.evaluation import clearance_change, point_errors  # noqa: E402
from emotional_avatar.deform import mesh_triangles  # noqa: E402
from emotional_avatar.mesh import PolyMesh, read_obj, read_target  # noqa: E402

MAKEHUMAN = ROOT.parent / "shared" / "data" / "meshes" / "makehuman"
ACCESSORIES = ("eyebrow001", "short02", "ponytail01")     # eyelashes01 is fitted to helper geometry, not skin
UNITS = ("jawOpen", "mouthSmileLeft", "mouthSmileRight", "browInnerUp", "browDownLeft", "browOuterUpRight")
BODY_VERTEX_COUNT, NECK_BASE_Y = 13380, 5.75
#: rows that are not following rows: the registration, and the similarity variants (triangle rule): no ST points
#: (the contact fit from the displaced start, the accessory's name not given, then given), ST points refined
VARIANTS = ("(rest)", "noST", "noST+name", "ST+refine")
VARIANT_TEXT = {"noST": ("no_st", "no ST points: the contact fit from the start, no name given"),
                "noST+name": ("no_st_named", "no ST points: the contact fit from the start, given the asset's name"),
                "ST+refine": ("st_refine", "8 ST points, then refine_similarity")}


def head_cut(base: PolyMesh) -> tuple[PolyMesh, np.ndarray]:
    """The default avatar's cut: skin polygons above the neck base, base.obj coordinates kept."""
    keep = np.zeros(base.n_vertices, dtype=bool)
    keep[:BODY_VERTEX_COUNT] = True
    keep &= base.vertices[:, 1] >= NECK_BASE_Y
    head, base_index = base.submesh(np.logical_and.reduceat(keep[base.corner_verts], base.loop_starts))
    head.groups = {}
    return head, base_index


def displaced_start(truth: np.ndarray, rng, angle_deg=4.0, scale=0.05, shift=0.1, noise=0.002) -> np.ndarray:
    """``truth`` moved by a random similarity about its centroid, plus Gaussian noise per coordinate."""
    rot = Rotation.from_rotvec(rng.normal(size=3) * np.deg2rad(angle_deg) / np.sqrt(3)).as_matrix()
    sim = Similarity(1 + rng.uniform(-scale, scale), rot, rng.normal(size=3) * shift / np.sqrt(3))
    c = truth.mean(axis=0)
    return sim.apply(truth - c) + c + rng.normal(size=truth.shape) * noise


def st_points(surface: Surface, truth: np.ndarray, start: np.ndarray, rng, count=8, near=0.05):
    """ST pairs as a user would give them: accessory vertices close to the skin, and the skin point below."""
    close = np.flatnonzero(np.abs(surface.closest(truth).signed_distance) <= near)
    idx = rng.choice(close, min(count, len(close)), replace=False)
    return start[idx], surface.closest(truth[idx]).point


def unit_field(name: str, n: int) -> np.ndarray:
    idx, delta = read_target(MAKEHUMAN / "base" / "faceunits_arkit" / f"{name}.target")
    out = np.zeros((n, 3))
    out[idx] = delta
    return out


def run(seed: int = 0, accessories=ACCESSORIES, units=UNITS, rules=("vertex", "triangle")) -> list[dict]:
    """All measurements as rows of a table (one row per accessory, rule and face unit)."""
    rng = np.random.default_rng(seed)
    base = read_obj(MAKEHUMAN / "base" / "base.obj")
    head, base_index = head_cut(base)
    tris = mesh_triangles(head)
    rest = Surface(head.vertices, tris)
    size = float(np.linalg.norm(head.vertices.max(0) - head.vertices.min(0)))
    rows = []
    for name in accessories:
        fit = read_mhclo(MAKEHUMAN / "accessories" / name / f"{name}.mhclo")
        mesh = read_obj(MAKEHUMAN / "accessories" / name / f"{name}.obj")
        truth = fit.apply(base.vertices)
        start = displaced_start(truth, rng)
        st = st_points(rest, truth, start, rng)
        accessory = PolyMesh(start, mesh.loop_starts, mesh.loop_totals, mesh.corner_verts)
        for label, kwargs in (("noST", {"st": None}), ("noST+name", {"st": None, "name": name}),
                              ("ST+refine", {"st": st, "refine": True})):
            reg = register_accessory(head, accessory, **kwargs)
            err = point_errors(reg.vertices, truth)
            rows.append({"accessory": name, "rule": "triangle", "unit": label, "mean": err["mean"], "max": err["max"]})
        for rule in rules:
            t0 = time.perf_counter()
            reg = register_accessory(head, accessory, st=st, rule=rule)
            seconds = time.perf_counter() - t0
            fit_err = point_errors(reg.vertices, truth)
            row = {"accessory": name, "rule": rule, "unit": "(rest)", "seconds": seconds,
                   "mean": fit_err["mean"], "max": fit_err["max"], "start_mean": point_errors(start, truth)["mean"],
                   "ld": reg.report["ld_points"], "gap": 0.0, "penetration": 0.0}
            rows.append(row)
            follower = AccessoryFollower.from_registration(reg)
            near = 0.1
            for unit in units:
                full = unit_field(unit, base.n_vertices)
                driven = fit.apply(base.vertices + full)
                moved = reg.vertices + follower.follow(full[base_index])
                deformed = Surface(head.vertices + full[base_index], tris)
                # the follower's own motion error (registration error removed) and its clearance change
                motion = point_errors(moved - reg.vertices, driven - truth)
                clear = clearance_change(rest, reg.vertices, deformed, moved, near)
                truth_clear = clearance_change(rest, truth, deformed, driven, near)
                rows.append({"accessory": name, "rule": rule, "unit": unit, "mean": motion["mean"],
                             "max": motion["max"], "abs_max": point_errors(moved, driven)["max"],
                             "unit_max": float(np.linalg.norm(driven - truth, axis=1).max()),
                             "gap": clear["gap"], "penetration": clear["penetration"],
                             "mhclo_gap": truth_clear["gap"], "mhclo_penetration": truth_clear["penetration"]})
    for row in rows:
        row["head_size"] = size
    return rows


def run_defaults(seed: int = 0) -> list[dict]:
    """The generated default accessories: registered back from a displaced start, then following face units."""
    from emotional_avatar.accessories.default import DEFAULT_ACCESSORIES

    rng = np.random.default_rng(seed)
    base = read_obj(MAKEHUMAN / "base" / "base.obj")
    head, base_index = head_cut(base)
    tris = mesh_triangles(head)
    rest = Surface(head.vertices, tris)
    rows = []
    for name, make in DEFAULT_ACCESSORIES.items():
        t0 = time.perf_counter()
        acc = make(head)
        made = time.perf_counter() - t0
        truth = acc.mesh.vertices
        start = displaced_start(truth, rng, noise=0.0)          # no noise: ST points move exactly with it
        # move the ST points with the accessory: the same similarity about the same centre
        from emotional_avatar.accessories import umeyama
        sim = umeyama(truth, start)
        accessory = PolyMesh(start, acc.mesh.loop_starts, acc.mesh.loop_totals, acc.mesh.corner_verts)
        t0 = time.perf_counter()
        reg = register_accessory(head, accessory, st=(sim.apply(acc.st_accessory), acc.st_face), ld=acc.ld,
                                 ks=acc.ks, kb=acc.kb)
        seconds = time.perf_counter() - t0
        err = point_errors(reg.vertices, truth)
        follower = AccessoryFollower.from_registration(reg)
        for unit in ("jawOpen", "mouthSmileLeft", "browInnerUp"):
            full = unit_field(unit, base.n_vertices)[base_index]
            u = follower.follow(full)
            deformed = Surface(head.vertices + full, tris)
            clear = clearance_change(rest, reg.vertices[acc.ld], deformed, reg.vertices[acc.ld] + u[acc.ld], 0.05)
            rows.append({"accessory": name, "vertices": acc.mesh.n_vertices, "ld": len(acc.ld), "made": made,
                         "face_motion": float(np.linalg.norm(full, axis=1).max()),
                         "seconds": seconds, "start": point_errors(start, truth)["mean"], "mean": err["mean"],
                         "max": err["max"], "unit": unit, "motion": float(np.linalg.norm(u, axis=1).max()),
                         "gap": clear["gap"], "penetration": clear["penetration"]})
    return rows


def hand_over(rows: list[dict], defaults: list[dict], seed: int) -> None:
    """The printed table's figures for run_all: errors in % of the head size, following in dm (worst over units)."""
    size = rows[0]["head_size"]
    start = (f"from its .mhclo fit displaced by a random similarity (4 deg, +-5 % scale, 0.1 dm shift) and 0.002 dm "
             f"noise, seed {seed}, on the head-and-neck cut of base.obj")
    figures.value("head_size_dm", size, "dm", "the head cut's bounding-box diagonal (the % figures' unit)")
    for r in rows:
        acc, rule = r["accessory"], r["rule"]
        if r["unit"] == "(rest)":
            what = f"MakeHuman's {acc} registered with 8 ST points, {rule} rule, {start}"
            figures.value(f"{acc}_{rule}_start_pct", 100 * r["start_mean"] / size, "% head size",
                          f"{what}: mean distance of the start from the fit")
            figures.value(f"{acc}_{rule}_mean_pct", 100 * r["mean"] / size, "% head size",
                          f"{what}: mean distance of the registered vertices from MakeHuman's fit")
            figures.value(f"{acc}_{rule}_max_pct", 100 * r["max"] / size, "% head size", f"{what}: largest distance")
            figures.value(f"{acc}_{rule}_ld_points", r["ld"], "vertices", f"{what}: LD points")
            figures.value(f"{acc}_{rule}_seconds", r["seconds"], "s", f"{what}: wall time of register_accessory, "
                          "one run, not pinned")
        elif r["unit"] in VARIANTS[1:]:
            variant, text = VARIANT_TEXT[r["unit"]]
            what = f"MakeHuman's {acc}, triangle rule, {text}, {start}"
            figures.value(f"{acc}_{variant}_mean_pct", 100 * r["mean"] / size, "% head size",
                          f"{what}: mean distance from MakeHuman's fit")
            figures.value(f"{acc}_{variant}_max_pct", 100 * r["max"] / size, "% head size", f"{what}: largest distance")
    following = [r for r in rows if r["unit"] not in VARIANTS]
    for acc, rule in dict.fromkeys((r["accessory"], r["rule"]) for r in following):
        own = [r for r in following if r["accessory"] == acc and r["rule"] == rule]
        what = (f"MakeHuman's {acc} registered ({rule} rule) then following each of {', '.join(UNITS)} at 1.0 "
                "(worst over the units)")
        figures.value(f"{acc}_{rule}_follow_mean_dm", max(r["mean"] for r in own), "dm", f"{what}: mean motion error "
                      "against the .mhclo fit driven by the same unit (registration error removed)")
        figures.value(f"{acc}_{rule}_follow_max_dm", max(r["max"] for r in own), "dm", f"{what}: largest motion error")
        figures.value(f"{acc}_{rule}_follow_gap_dm", max(r["gap"] for r in own), "dm", f"{what}: largest clearance "
                      "gain (gap) of the vertices within 0.1 dm of the skin")
        figures.value(f"{acc}_{rule}_follow_penetration_dm", max(r["penetration"] for r in own), "dm",
                      f"{what}: largest clearance loss into the skin (penetration)")
        figures.value(f"{acc}_{rule}_mhclo_gap_dm", max(r["mhclo_gap"] for r in own), "dm",
                      f"{what}: the .mhclo fit's own largest gap, for comparison")
    for name in dict.fromkeys(r["accessory"] for r in defaults):
        own = [r for r in defaults if r["accessory"] == name]
        what = (f"the generated default {name} ({own[0]['vertices']} vertices), registered back with its ST and LD "
                f"points from a random similarity (no noise), seed {seed}")
        figures.value(f"default_{name}_made_s", own[0]["made"], "s", f"{what}: making it, wall time, not pinned")
        figures.value(f"default_{name}_seconds", own[0]["seconds"], "s", f"{what}: registering it, wall time, not "
                      "pinned")
        figures.value(f"default_{name}_max_dm", own[0]["max"], "dm", f"{what}: largest distance from where it was made")
        figures.value(f"default_{name}_penetration_dm", max(r["penetration"] for r in own), "dm",
                      f"{what}; then following jawOpen, mouthSmileLeft, browInnerUp: largest LD-point penetration "
                      "into the deformed skin")
        figures.value(f"default_{name}_gap_dm", max(r["gap"] for r in own), "dm", f"{what}; then following the same "
                      "units: largest LD-point gap from the deformed skin")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rows = run(args.seed)
    size = rows[0]["head_size"]
    print(f"head size (bbox diagonal) {size:.3f} dm; distances in dm (and % of head size)")
    print("registration: accessory, rule, LD points, start error mean -> fit error mean / max, seconds")
    for r in rows:
        if r["unit"] == "(rest)":
            print(f"  {r['accessory']:11s} {r['rule']:8s} LD {r['ld']:5d}  start {r['start_mean']:.4f} -> "
                  f"mean {r['mean']:.4f} ({100 * r['mean'] / size:.2f}%) max {r['max']:.4f} "
                  f"({100 * r['max'] / size:.2f}%)  {r['seconds']:.2f} s")
    print("similarity variants (triangle rule; the default above is ST only, not refined): no ST points "
          "(contact fit from the start, no name / the asset's name), ST points refined")
    for r in rows:
        if r["unit"] in VARIANTS[1:]:
            print(f"  {r['accessory']:11s} {r['unit']:9s} mean {r['mean']:.4f} ({100 * r['mean'] / size:.2f}%) "
                  f"max {r['max']:.4f} ({100 * r['max'] / size:.2f}%)")
    print("following: accessory, rule, unit, |unit| max, motion error mean / max vs mhclo-driven, "
          "abs distance max, gap, penetration (mhclo's own gap, penetration)")
    for r in rows:
        if r["unit"] not in VARIANTS:
            print(f"  {r['accessory']:11s} {r['rule']:8s} {r['unit']:16s} {r['unit_max']:.4f}  "
                  f"motion {r['mean']:.5f} / {r['max']:.5f}  abs {r['abs_max']:.4f}  gap {r['gap']:.5f} "
                  f"pen {r['penetration']:.5f}  (mhclo {r['mhclo_gap']:.5f}, {r['mhclo_penetration']:.5f})")
    print("default accessories (generated): vertices, LD, made in s, start error -> fit error, following a unit: "
          "max accessory motion, LD-point gap and penetration against the deformed skin")
    defaults = run_defaults(args.seed)
    for r in defaults:
        print(f"  {r['accessory']:9s} {r['vertices']:6d} v {r['ld']:5d} LD  made {r['made']:.2f} s  registered "
              f"{r['seconds']:.2f} s  start {r['start']:.4f} -> mean {r['mean']:.5f} max {r['max']:.5f}  "
              f"{r['unit']:15s} face max {r['face_motion']:.4f} accessory max {r['motion']:.4f}"
              f" gap {r['gap']:.5f} pen {r['penetration']:.5f}")
    hand_over(rows, defaults, args.seed)


if __name__ == "__main__":
    main()
