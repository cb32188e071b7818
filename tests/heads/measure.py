"""Avatar Set-up on a head, then every EA expression key at 1.0 measured (emotional_avatar.deform.quality).

Displacements are reported in millimetres (mesh units x the head's metres per unit x 1000), so one bound
holds for a decimetre head and a centimetre one alike.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import bpy

from emotional_avatar.deform import quality
from emotional_avatar.deform.regions import components
from emotional_avatar.handles import HANDLE_LANDMARKS

#: the keys set-up writes that carry an expression ("EA live" is live mode's, all zero at set-up)
EXPRESSION_KEYS = ("EA happy", "EA angry", "EA surprised", "EA sad", "EA detail brow narrow",
                   "EA detail mouth open")
#: the mouth region: vertices within this many mouth widths (corner to corner) of the mouth's centre
MOUTH_RADIUS_WIDTHS = 0.75
#: an inner-lip handle farther than this many mouth widths from the mouth's centre is not on the lips
LIP_RADIUS_WIDTHS = 0.6
#: the back of the head starts this many face widths (ear to ear) behind the ears' plane (~3.5 cm on an adult:
#: the skull behind the mastoids, which no expression moves; a face mask has nothing there)
BACK_MARGIN_WIDTHS = 0.25


def _blender(name: str):
    from emotional_avatar.cli.blender_layer import import_blender_module

    return import_blender_module(name)


@contextmanager
def recording_placement(record: list):
    """Keep the HandlePlacement that Avatar Set-up computes (it reports only its vertices): rays missed."""
    users = [_blender(name) for name in ("operators.setup", "operators.adapters.rig_setup")]   # its callers
    original = _blender("operators.adapters.handles").place_avatar_handles

    def place(obj):
        placement = original(obj)
        record.append(placement)
        return placement

    for module in users:
        module.place_avatar_handles = place
    try:
        yield record
    finally:
        for module in users:
            module.place_avatar_handles = original


@dataclass
class HeadSetup:
    """A head after Avatar Set-up: what set-up did, and the regions the checks look at."""

    obj: bpy.types.Object
    seconds: float
    rays_missed: int
    fixed_fraction: float
    unit_mm: float                      # millimetres per mesh unit
    rest: np.ndarray                    # (n, 3) mesh units
    triangles: np.ndarray
    handle_of: dict[int, int]           # FaceMesh landmark -> vertex
    frame: quality.FaceFrame
    mouth: np.ndarray                   # vertices around the mouth
    lip_pairs: np.ndarray               # which UPPER/LOWER_INNER_LIP pairs lie on the lips at rest
    neck: np.ndarray                    # the neck cut (a mask's outer boundary)
    back: np.ndarray                    # the back of the skull (empty on a mask)
    edges: np.ndarray = field(repr=False, default=None)


def set_up(obj: bpy.types.Object, unit_m: float) -> HeadSetup:
    """Run Avatar Set-up through the operator on ``obj`` and find the regions to check."""
    for other in bpy.context.view_layer.objects:
        other.select_set(False)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    placements = []
    with recording_placement(placements):
        start = time.perf_counter()
        assert bpy.ops.avatar.setup_avatar() == {'FINISHED'}
        seconds = time.perf_counter() - start
    rig = _blender("operators.adapters.rig").read_rig(obj)
    mesh = _blender("operators.adapters.meshes").polymesh_from_mesh(obj.data)
    rest, triangles = mesh.vertices, mesh.triangulate()[0]
    handle_of = dict(zip(HANDLE_LANDMARKS.tolist(), rig.handle_vertices.tolist()))
    frame = quality.face_frame({k: rest[v] for k, v in handle_of.items()})
    width = np.linalg.norm(rest[handle_of[61]] - rest[handle_of[291]])
    upper, lower = (rest[[handle_of[k] for k in lip]] for lip in (quality.UPPER_INNER_LIP, quality.LOWER_INNER_LIP))
    return HeadSetup(obj, seconds, int(placements[-1].missed.sum()), len(rig.fixed_vertices) / len(rest),
                     unit_m * 1000.0, rest, triangles, handle_of, frame, _mouth_region(rest, handle_of, frame),
                     quality.lip_pairs_on_mouth(upper, lower, frame, LIP_RADIUS_WIDTHS * width),
                     quality.neck_cut(rest, triangles, frame),
                     _back_region(rest, triangles, handle_of, frame), quality.mesh_edges(triangles))


def _mouth_region(rest, handle_of, frame) -> np.ndarray:
    width = np.linalg.norm(rest[handle_of[61]] - rest[handle_of[291]])
    return np.flatnonzero(np.linalg.norm(rest - frame.origin, axis=1) < MOUTH_RADIUS_WIDTHS * width)


def _back_region(rest, triangles, handle_of, frame) -> np.ndarray:
    """Behind the ears and above the eyes, on the skin: the nose's piece (loose eyeballs and teeth are not
    the skull)."""
    labels = components(len(rest), triangles)
    skin = np.flatnonzero(labels == labels[handle_of[1]])
    ears = rest[[handle_of[234], handle_of[454]]]
    width = np.linalg.norm(ears[0] - ears[1])
    eyes = rest[[handle_of[k] for k in (33, 133, 263, 362)]]
    return quality.back_of_head(rest, frame, ears, eyes, skin, margin=BACK_MARGIN_WIDTHS * width)


def key_shape(obj: bpy.types.Object, name: str) -> np.ndarray:
    """The shape key ``name`` at 1.0 alone: its own coordinates (n, 3), in mesh units."""
    co = np.empty(len(obj.data.vertices) * 3, dtype=np.float64)
    obj.data.shape_keys.key_blocks[name].points.foreach_get("co", co)
    return co.reshape(-1, 3)


@dataclass(frozen=True)
class KeyMeasures:
    """One key's checks; lengths in millimetres."""

    inverted: int                 # triangles flipped or collapsed
    inverted_mouth: int           # of which around the mouth (a corner in the mouth region)
    mouth_stretch: float          # worst edge length ratio around the mouth
    lip_gap_mm: float             # smallest upper-over-lower inner-lip height (rest: see HeadSetup)
    lips_cross: bool
    neck_mm: float                # largest motion of the neck cut
    back_mm: float                # largest motion of the back of the head (0 when it has none)
    face_mm: float                # largest motion anywhere (how strong the key is)


def stray_lip_handles(head: HeadSetup) -> list[tuple[int, int, float]]:
    """Inner-lip pairs left out of the lip checks: (upper landmark, lower landmark, farthest distance from
    the mouth's centre in mm) for each pair with a handle off the lips."""
    out = []
    for k in np.flatnonzero(~head.lip_pairs):
        u, lo = quality.UPPER_INNER_LIP[k], quality.LOWER_INNER_LIP[k]
        far = max(np.linalg.norm(head.rest[head.handle_of[m]] - head.frame.origin) for m in (u, lo))
        out.append((u, lo, round(float(far) * head.unit_mm, 1)))
    return out


def _lips(points: np.ndarray, head: HeadSetup) -> tuple[np.ndarray, np.ndarray]:
    """The upper and lower inner-lip handle positions of the pairs on the lips."""
    upper = points[[head.handle_of[k] for k in quality.UPPER_INNER_LIP]]
    lower = points[[head.handle_of[k] for k in quality.LOWER_INNER_LIP]]
    return upper[head.lip_pairs], lower[head.lip_pairs]


def rest_lip_gap_mm(head: HeadSetup) -> float:
    """The inner lips' smallest gap at rest (mm), over the pairs on the lips."""
    if not head.lip_pairs.any():
        return float("nan")
    return quality.lip_gap(*_lips(head.rest, head), head.frame) * head.unit_mm


def measure_key(head: HeadSetup, name: str) -> KeyMeasures:
    """Every check of the key ``name`` at 1.0 on the set-up head."""
    shape = key_shape(head.obj, name)
    rest_upper, rest_lower = _lips(head.rest, head)
    upper, lower = _lips(shape, head)
    mm = head.unit_mm
    if not head.lip_pairs.any():            # no lip to judge: a failed check, not a pass
        gap, cross = float("nan"), True
    else:
        gap = quality.lip_gap(upper, lower, head.frame) * mm
        cross = quality.lips_cross(rest_upper, rest_lower, upper, lower, head.frame)
    inverted = quality.inverted_triangles(head.rest, shape, head.triangles)
    near_mouth = np.zeros(len(shape), dtype=bool)
    near_mouth[head.mouth] = True
    return KeyMeasures(
        inverted=len(inverted),
        inverted_mouth=int(near_mouth[head.triangles[inverted]].any(axis=1).sum()),
        mouth_stretch=quality.edge_stretch(head.rest, shape, head.edges, head.mouth),
        lip_gap_mm=gap,
        lips_cross=cross,
        neck_mm=quality.region_motion(head.rest, shape, head.neck) * mm,
        back_mm=quality.region_motion(head.rest, shape, head.back) * mm,
        face_mm=quality.region_motion(head.rest, shape, np.arange(len(shape))) * mm,
    )
