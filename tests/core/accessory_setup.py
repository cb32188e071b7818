"""Test helper: a MakeHuman accessory displaced from its mhclo fit, to be registered back."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from emotional_avatar.accessories import Similarity, Surface, read_mhclo
from emotional_avatar.deform import mesh_triangles
from emotional_avatar.mesh import PolyMesh, read_obj

from makehuman_head import head_cut


def displaced_accessory(makehuman_dir, name, seed=0, angle_deg=4.0, scale=0.05, shift=0.1, noise=0.002,
                        st_count=8):
    """``(head, base, base_index, truth (k, 3), accessory PolyMesh at a displaced start, st pairs)``.

    ST pairs are what a user would give: accessory vertices near the skin, with the skin point
    closest to where each truly belongs.
    """
    rng = np.random.default_rng(seed)
    base, head, base_index = head_cut(makehuman_dir)
    fit = read_mhclo(makehuman_dir / "accessories" / name / f"{name}.mhclo")
    mesh = read_obj(makehuman_dir / "accessories" / name / f"{name}.obj")
    truth = fit.apply(base.vertices)
    rot = Rotation.from_rotvec(rng.normal(size=3) * np.deg2rad(angle_deg) / np.sqrt(3)).as_matrix()
    sim = Similarity(1 + rng.uniform(-scale, scale), rot, rng.normal(size=3) * shift / np.sqrt(3))
    centre = truth.mean(axis=0)
    start = sim.apply(truth - centre) + centre + rng.normal(size=truth.shape) * noise
    surface = Surface(head.vertices, mesh_triangles(head))
    close = np.flatnonzero(np.abs(surface.closest(truth).signed_distance) <= 0.05)
    idx = rng.choice(close, min(st_count, len(close)), replace=False)
    st = (start[idx], surface.closest(truth[idx]).point)
    accessory = PolyMesh(start, mesh.loop_starts, mesh.loop_totals, mesh.corner_verts)
    return head, base, base_index, fit, truth, accessory, st
