"""What the mouth's parts ride on: the upper teeth with the skull, the lower teeth and the tongue with the jaw.

Each part is a rigid prop (``accessories.rigid``): its binding ties a few of its vertices (the contact
points) to the skin, and every pose is the rigid motion that best follows that skin. Which skin:

- the skull's: skin none of the 52 ARKit face units moves, above the eyes (the cranium). An expression
  that lifts the upper lip or the cheeks does not move the upper teeth, as it does not in a face;
- the jaw's: the outer skin that ``jawOpen`` carries with at least ``JAW_SHARE`` of its largest motion
  (the chin and the jaw's sides; not the lips, which also stretch and roll), and the mouth's inside below
  its opening (the floor and the lower vestibule): the walls the lower teeth and the tongue must stay
  within as the expressions draw them about (the chin alone let the molars leave the mouth as it opened).

The contact points are spread over the part (farthest-point sampling), each bound to the closest point
of that skin (binding rule "triangle": the skin point's motion is the contact's).
"""

from __future__ import annotations

import numpy as np

from ..accessories.binding import Binding, bind
from ..geometry.closest import Surface
from ..errors import InvalidInputError
from ..mesh import PolyMesh
from .mouth import lip_polygons, opening_rim

SKULL_ABOVE_EYES = 0.3        # the skull's skin starts this far above the eyes' centres (decimetres)
STILL = 1e-6                  # a face unit's offset below this is no motion
JAW_SHARE = 0.6
BELOW_OPENING = 0.015         # the mouth's inside this far below the opening's lowest point rides with the jaw
CONTACTS = 24


def skull_skin(avatar) -> np.ndarray:
    """Head vertices of the cranium that no face unit moves ``(k,) int64`` (``avatar``: a DefaultAvatar)."""
    V = avatar.head.vertices
    moved = np.zeros(len(V), dtype=bool)
    for idx, delta in avatar.face_units.values():
        moved[idx[np.linalg.norm(delta, axis=1) > STILL]] = True
    above = V[:, 1] > avatar.eye_centres[:, 1].max() + SKULL_ABOVE_EYES
    return np.flatnonzero(above & ~moved)


def jaw_skin(avatar) -> np.ndarray:
    """The jaw's skin ``(k,)``: outer skin ``jawOpen`` moves with at least ``JAW_SHARE`` of its largest motion,
    and the mouth's inside below its opening."""
    if "jawOpen" not in avatar.face_units:
        raise InvalidInputError("the default avatar has no 'jawOpen' face unit: run set-up again")
    motion = np.linalg.norm(avatar.face_unit_dense("jawOpen"), axis=1)
    head = avatar.head
    polygons = np.concatenate([avatar.mouth_polygons, lip_polygons(head, avatar.mouth_polygons)])
    corner_poly = np.repeat(np.arange(head.n_polygons), head.loop_totals)
    lips_or_inside = np.zeros(head.n_vertices, dtype=bool)
    lips_or_inside[head.corner_verts[np.isin(corner_poly, polygons)]] = True
    outer = np.flatnonzero((motion >= JAW_SHARE * motion.max()) & ~lips_or_inside)
    inside = np.unique(head.corner_verts[np.isin(corner_poly, avatar.mouth_polygons)])
    below = head.vertices[opening_rim(head, avatar.mouth_polygons), 1].min() - BELOW_OPENING
    return np.union1d(outer, inside[head.vertices[inside, 1] < below])


def spread_points(points: np.ndarray, count: int) -> np.ndarray:
    """Indices of ``count`` of ``points (n, 3)`` spread over them (farthest-point sampling from the first)."""
    count = min(count, len(points))
    chosen = [0]
    distance = np.linalg.norm(points - points[0], axis=1)
    for _ in range(count - 1):
        chosen.append(int(distance.argmax()))
        distance = np.minimum(distance, np.linalg.norm(points - points[chosen[-1]], axis=1))
    return np.sort(np.array(chosen, dtype=np.int64))


def rigid_binding(face: PolyMesh, part: PolyMesh, skin: np.ndarray, contacts: int = CONTACTS) -> Binding:
    """The rigid binding of ``part`` to the ``skin`` vertices of ``face`` (both in the face's frame)."""
    skin_mask = np.zeros(face.n_vertices, dtype=bool)
    skin_mask[np.asarray(skin, dtype=np.int64)] = True
    triangles, _ = face.triangulate()
    on_skin = triangles[skin_mask[triangles].all(axis=1)]
    if len(on_skin) < 3:
        raise InvalidInputError("too little skin to bind the mouth's parts to")
    ld = spread_points(part.vertices, contacts)
    binding = bind(face, Surface(face.vertices, on_skin), part.vertices[ld], ld, part.n_vertices, "triangle")
    binding.motion = "rigid"
    return binding
