"""Rigid props (glasses, hats, earrings, helmets): they follow the face without bending.

A rigid prop is bound by its contact points (the nose pads and the ends of the temples of a pair of
glasses, the inner band of a hat) like a deforming accessory's LD points, but it never deforms: each
pose is the rigid motion (rotation and translation, Kabsch/Umeyama without scale) that best takes the
contact points from their rest place to where the skin under them went. So the prop keeps its shape
exactly and stays in the local frame of its contact points.
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from ..geometry.similarity import Similarity, umeyama
from ..mesh import PolyMesh
from .binding import Binding

RIGID_WORDS = ("glasses", "spectacle", "sunglass", "hat", "cap", "helmet", "earring", "crown", "tiara", "mask")
DEFORM_WORDS = ("hair", "brow", "lash", "beard", "moustache", "mustache", "topknot", "ponytail")
MIN_CONTACTS = 3
# A mesh touching the skin with less than this fraction of its vertices, standing off elsewhere, is a prop
RIGID_CONTACT_FRACTION = 0.08


def default_motion(name: str, contact_fraction: float) -> str:
    """``"rigid"`` or ``"deform"`` for an accessory: by the words of its name, else by its shape.

    Hair, brows and beards bend with the face; glasses, hats and earrings do not. A nameless mesh that
    touches the skin with under :data:`RIGID_CONTACT_FRACTION` of its vertices (a few pads, a band)
    is taken for a prop.
    """
    lowered = name.lower()
    if any(word in lowered for word in DEFORM_WORDS):
        return "deform"
    if any(word in lowered for word in RIGID_WORDS):
        return "rigid"
    return "rigid" if contact_fraction < RIGID_CONTACT_FRACTION else "deform"


def rigid_motion(rest_contacts: np.ndarray, moved_contacts: np.ndarray) -> Similarity:
    """The rotation and translation (scale 1) taking ``rest_contacts (k, 3)`` closest to ``moved_contacts``."""
    return umeyama(rest_contacts, moved_contacts, with_scale=False)


class RigidFollower:
    """Moves a rigid prop with the face through its contact points (``binding.accessory_vertices``).

    Same interface as :class:`AccessoryFollower` where the maths allows: :meth:`follow` and
    :meth:`shape_key` give exact rigid poses; per frame, :meth:`contact_map` (``S · B_face``) takes
    the face handles to the contact points and :meth:`pose` turns their motion into the prop's.
    """

    motion = "rigid"

    def __init__(self, binding: Binding, rest: np.ndarray):
        rest = np.asarray(rest, dtype=np.float64)
        if len(binding.accessory_vertices) < MIN_CONTACTS:
            raise InvalidInputError(f"a rigid prop needs at least {MIN_CONTACTS} contact points, "
                                    f"this one has {len(binding.accessory_vertices)}")
        if len(rest) != binding.n_accessory_vertices:
            raise InvalidInputError("the rigid prop's vertices do not match its binding")
        self.binding = binding
        self.rest = rest
        self.contacts = rest[binding.accessory_vertices]
        self.selection = binding.selection_matrix()

    @classmethod
    def from_binding(cls, binding: Binding, fitted: PolyMesh) -> "RigidFollower":
        binding.check_accessory(fitted)
        return cls(binding, fitted.vertices)

    def pose(self, contact_displacements: np.ndarray) -> np.ndarray:
        """Prop displacements ``(n, 3) float32`` for contact-point displacements ``(k, 3)``."""
        motion = rigid_motion(self.contacts, self.contacts + contact_displacements)
        return (motion.apply(self.rest) - self.rest).astype(np.float32)

    def follow(self, face_displacements: np.ndarray) -> np.ndarray:
        """Prop displacements ``(n, 3) float32`` for face displacements ``(n_face, 3)``."""
        u = np.asarray(face_displacements, dtype=np.float64)
        if u.shape != (self.binding.n_face_vertices, 3):
            raise InvalidInputError(f"expected ({self.binding.n_face_vertices}, 3) face displacements, got {u.shape}")
        return self.pose(self.selection @ u)

    def shape_key(self, face_key: np.ndarray) -> np.ndarray:
        """The prop's shape key for a face key: its exact rigid pose there."""
        return self.follow(face_key)

    def shape_keys(self, face_keys: np.ndarray) -> np.ndarray:
        """The prop's keys ``(K, n, 3)`` for ``K`` face keys ``(K, n_face, 3)``: each its exact rigid pose."""
        return np.stack([self.shape_key(key) for key in np.asarray(face_keys)])

    def contact_map(self, face_basis) -> np.ndarray:
        """``S · B_face`` ``(k, h) float32``: contact-point displacements from face handle displacements."""
        if face_basis.n_vertices_ != self.binding.n_face_vertices:
            raise InvalidInputError("the face basis was made for a different face mesh than the binding")
        return np.asarray(self.selection @ face_basis.full_matrix().astype(np.float64), dtype=np.float32)


def contact_points(heights: np.ndarray, distance: float) -> np.ndarray:
    """The contact points of a prop from its vertices' ``heights (n,)`` above the skin: those within
    ``distance``, or the :data:`MIN_CONTACTS` nearest when fewer touch."""
    gap = np.abs(np.asarray(heights, dtype=np.float64))
    near = np.flatnonzero(gap <= distance)
    if len(near) < MIN_CONTACTS:
        near = np.argsort(gap)[:MIN_CONTACTS]
    return np.sort(near).astype(np.int64)
