"""Accessories following the face (Cho et al. 2015, Sec. 5.1): ``u_acc = B_acc · S · u_face``, linear throughout."""

from __future__ import annotations

import numpy as np

from ..deform import DeformationBasis
from ..errors import InvalidInputError
from ..mesh import PolyMesh
from .binding import Binding


class AccessoryFollower:
    """Moves a registered accessory with the face.

    ``S`` (from the binding) selects/interpolates the face displacements at the LD points and
    ``B_acc`` (the accessory's basis with the LD points as handles) spreads them over the accessory.
    Since both are linear, a face shape key maps to an accessory shape key exactly
    (:meth:`shape_key`), and a face basis composes to one accessory basis (:meth:`composed`).
    """

    def __init__(self, binding: Binding, basis: DeformationBasis):
        if len(basis.handles_) != len(binding.accessory_vertices) or \
                not np.array_equal(basis.handles_, binding.accessory_vertices):
            raise InvalidInputError("the accessory basis and binding disagree on the LD points")
        self.binding = binding
        self.basis = basis
        self.selection = binding.selection_matrix()

    @classmethod
    def from_registration(cls, registration) -> "AccessoryFollower":
        return cls(registration.binding, registration.basis)

    @classmethod
    def from_binding(cls, binding: Binding, fitted: PolyMesh) -> "AccessoryFollower":
        """Rebuild the follower from a saved binding and the fitted accessory (as written by ``register``).

        The basis is recomputed (about a second for thousands of vertices) rather than stored.
        """
        binding.check_accessory(fitted)
        basis = DeformationBasis(ks=binding.ks, kb=binding.kb).fit(fitted, binding.accessory_vertices)
        return cls(binding, basis)

    def follow(self, face_displacements: np.ndarray) -> np.ndarray:
        """Accessory displacements ``(n_acc, 3) float32`` for face displacements ``(n_face, 3)``."""
        u = np.asarray(face_displacements)
        if u.shape != (self.binding.n_face_vertices, 3):
            raise InvalidInputError(f"expected ({self.binding.n_face_vertices}, 3) face displacements, got {u.shape}")
        return self.basis.apply(self.selection @ u)

    def shape_key(self, face_key: np.ndarray) -> np.ndarray:
        """The accessory shape key (displacements ``(n_acc, 3)``) that goes with a face shape key."""
        return self.follow(face_key)

    def shape_keys(self, face_keys: np.ndarray) -> np.ndarray:
        """Accessory keys ``(K, n_acc, 3)`` for ``K`` face keys ``(K, n_face, 3)``: one matrix product for all.

        ``B_acc`` is read once instead of once per key; for the default avatar's 59 keys this is what keeps
        writing an accessory's keys well under a second.
        """
        u = np.asarray(face_keys)
        if u.ndim != 3 or u.shape[1:] != (self.binding.n_face_vertices, 3):
            raise InvalidInputError(f"expected (K, {self.binding.n_face_vertices}, 3) face keys, got {u.shape}")
        at_ld = np.stack([self.selection @ key for key in u])             # (K, h, 3) at the LD points
        count, h = at_ld.shape[:2]
        stacked = np.ascontiguousarray(at_ld.transpose(1, 0, 2).reshape(h, count * 3), dtype=np.float32)
        return (self.basis.full_matrix() @ stacked).reshape(-1, count, 3).transpose(1, 0, 2)

    def composed(self, face_basis: DeformationBasis) -> np.ndarray:
        """``B_acc · S · B_face`` ``(n_acc, h) float32``: accessory displacements from face handles directly."""
        if face_basis.n_vertices_ != self.binding.n_face_vertices:
            raise InvalidInputError("the face basis was made for a different face mesh than the binding")
        at_ld = self.selection @ face_basis.full_matrix().astype(np.float64)       # (k, h)
        return (self.basis.full_matrix().astype(np.float64) @ at_ld).astype(np.float32)
