"""What Avatar Set-up computes for one face mesh, stored with the .blend as validated JSON.

The rig keeps the handle vertices, the fixed region, the thin-shell weights and a fingerprint of the
mesh; the basis itself is recomputed from them when needed (a fraction of a second; shape keys hold
its products in the .blend). A mesh edited after set-up no longer matches its fingerprint and is
refused with a message, never an IndexError.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field

import numpy as np

from ..deform import DeformationBasis
from ..errors import InvalidInputError
from ..mesh import PolyMesh

FORMAT = "emotional_avatar.rig"
VERSION = 1


class MeshChangedError(InvalidInputError):
    """The mesh is not the one the rig was set up on."""


def fingerprint(mesh: PolyMesh) -> str:
    """Hash of the topology and (to 1e-4) the rest positions: changes when the mesh is edited."""
    digest = hashlib.sha256()
    for array in (mesh.loop_totals, mesh.corner_verts):
        digest.update(np.ascontiguousarray(array, dtype=np.int64).tobytes())
    digest.update(np.round(mesh.vertices, 4).astype(np.float32).tobytes())
    return digest.hexdigest()[:32]


@dataclass
class AvatarRig:
    """Handles (100 vertices in HANDLE_LANDMARKS order), fixed vertices and thin-shell weights."""

    handle_vertices: np.ndarray
    fixed_vertices: np.ndarray
    n_vertices: int
    mesh_fingerprint: str
    pivot: np.ndarray = field(default_factory=lambda: np.zeros(3))   # head rotation centre (neck)
    ks: float = 0.1
    kb: float = 1.0

    @classmethod
    def create(cls, mesh: PolyMesh, handle_vertices, fixed_vertices, ks=0.1, kb=1.0) -> "AvatarRig":
        v = mesh.vertices
        low = v[:, 1].min()
        neck = v[v[:, 1] < low + 0.1 * np.ptp(v[:, 1])]
        pivot = np.array([neck[:, 0].mean(), low, neck[:, 2].mean()])
        return cls(np.asarray(handle_vertices, dtype=np.int64), np.asarray(fixed_vertices, dtype=np.int64),
                   mesh.n_vertices, fingerprint(mesh), pivot, float(ks), float(kb))

    def check(self, mesh: PolyMesh) -> None:
        """Raise MeshChangedError when ``mesh`` is not the mesh this rig was made for."""
        if mesh.n_vertices != self.n_vertices:
            raise MeshChangedError(f"the mesh has {mesh.n_vertices} vertices but was set up with "
                                   f"{self.n_vertices}: run Avatar Set-up again")
        if fingerprint(mesh) != self.mesh_fingerprint:
            raise MeshChangedError("the mesh was edited after Avatar Set-up: run Avatar Set-up again")

    def fit_basis(self, mesh: PolyMesh) -> DeformationBasis:
        """The thin-shell basis of this rig on ``mesh`` (checked first)."""
        self.check(mesh)
        return DeformationBasis(ks=self.ks, kb=self.kb).fit(mesh, self.handle_vertices, self.fixed_vertices)

    def handle_positions(self, mesh: PolyMesh) -> np.ndarray:
        return mesh.vertices[self.handle_vertices]

    # -- storage ----------------------------------------------------------------------------
    def to_json(self) -> str:
        return json.dumps({"format": FORMAT, "version": VERSION,
                           "handle_vertices": self.handle_vertices.tolist(),
                           "fixed_vertices": self.fixed_vertices.tolist(),
                           "n_vertices": self.n_vertices, "mesh_fingerprint": self.mesh_fingerprint,
                           "pivot": self.pivot.tolist(), "ks": self.ks, "kb": self.kb})

    @classmethod
    def from_json(cls, text: str) -> "AvatarRig":
        """Parse and validate; any problem is an InvalidInputError naming it."""
        try:
            doc = json.loads(text)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"avatar set-up data is not JSON ({exc}): run Avatar Set-up again") from None
        if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("version") != VERSION:
            raise InvalidInputError("avatar set-up data has an unknown format: run Avatar Set-up again")
        try:
            n = int(doc["n_vertices"])
            handles = np.asarray(doc["handle_vertices"], dtype=np.int64)
            fixed = np.asarray(doc["fixed_vertices"], dtype=np.int64)
            rig = cls(handles, fixed, n, str(doc["mesh_fingerprint"]),
                      np.asarray(doc["pivot"], dtype=np.float64).reshape(3), float(doc["ks"]), float(doc["kb"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise InvalidInputError(f"avatar set-up data is malformed ({exc}): run Avatar Set-up again") from None
        for name, idx in (("handle", handles), ("fixed", fixed)):
            if idx.ndim != 1 or (len(idx) and (idx.min() < 0 or idx.max() >= n)):
                raise InvalidInputError(f"avatar set-up data has invalid {name} vertices: run Avatar Set-up again")
        if len(np.unique(handles)) != len(handles):
            raise InvalidInputError("avatar set-up data lists a handle twice: run Avatar Set-up again")
        return rig
