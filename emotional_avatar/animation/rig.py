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
from ..files import parse_json
from ..mesh import PolyMesh

FORMAT = "emotional_avatar.rig"
VERSION = 1
MAX_VERTICES = 10_000_000
MAX_STIFFNESS = 1e6
MAX_MAGNITUDE = 1e6         # the pivot, in the mesh's units


class MeshChangedError(InvalidInputError):
    """The mesh is not the one the rig was set up on."""


def fingerprint(mesh: PolyMesh) -> str:
    """Hash of the topology and (to 1e-4) the rest positions: changes when the mesh is edited."""
    digest = hashlib.sha256()
    for array in (mesh.loop_totals, mesh.corner_verts):
        digest.update(np.ascontiguousarray(array, dtype=np.int64).tobytes())
    digest.update(np.round(mesh.vertices, 4).astype(np.float32).tobytes())
    return digest.hexdigest()[:32]


def neck_pivot(vertices: np.ndarray) -> np.ndarray:
    """The head's rotation centre: the middle of the lowest tenth of the mesh (+Y up), at its lowest point."""
    v = np.asarray(vertices, dtype=np.float64)
    low = v[:, 1].min()
    neck = v[v[:, 1] < low + 0.1 * np.ptp(v[:, 1])]
    return np.array([neck[:, 0].mean(), low, neck[:, 2].mean()])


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
    #: (k, 3) vertex, first and second leader; and (k,) weights: vertices that move as a blend of two
    #: others (a mouth bag added by Avatar Set-up follows its lips; see DeformationBasis.fit)
    followers: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))
    follower_weights: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @classmethod
    def create(cls, mesh: PolyMesh, handle_vertices, fixed_vertices, ks=0.1, kb=1.0,
               followers=None, follower_weights=None) -> "AvatarRig":
        pivot = neck_pivot(mesh.vertices)
        rig = cls(np.asarray(handle_vertices, dtype=np.int64), np.asarray(fixed_vertices, dtype=np.int64),
                  mesh.n_vertices, fingerprint(mesh), pivot, float(ks), float(kb))
        if followers is not None and len(followers):
            rig.followers = np.asarray(followers, dtype=np.int64).reshape(-1, 3)
            rig.follower_weights = np.asarray(follower_weights, dtype=np.float64).reshape(-1)
        return rig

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
        followers = None
        if len(self.followers):
            followers = (self.followers[:, 0], self.followers[:, 1:], self.follower_weights)
        return DeformationBasis(ks=self.ks, kb=self.kb).fit(mesh, self.handle_vertices, self.fixed_vertices,
                                                            followers=followers)

    def handle_positions(self, mesh: PolyMesh) -> np.ndarray:
        return mesh.vertices[self.handle_vertices]

    # -- storage ----------------------------------------------------------------------------
    def to_json(self) -> str:
        doc = {"format": FORMAT, "version": VERSION,
               "handle_vertices": self.handle_vertices.tolist(),
               "fixed_vertices": self.fixed_vertices.tolist(),
               "n_vertices": self.n_vertices, "mesh_fingerprint": self.mesh_fingerprint,
               "pivot": self.pivot.tolist(), "ks": self.ks, "kb": self.kb}
        if len(self.followers):                 # only rigs with a mouth bag carry them
            doc["followers"] = [[*map(int, f), float(w)] for f, w in zip(self.followers, self.follower_weights)]
        return json.dumps(doc)

    @classmethod
    def from_json(cls, text: str) -> "AvatarRig":
        """Parse and validate; any problem is an InvalidInputError naming it."""
        if not isinstance(text, str):
            raise InvalidInputError("avatar set-up data is not text: run Avatar Set-up again")
        try:
            doc = parse_json(text, "avatar set-up data")
        except InvalidInputError:
            raise InvalidInputError("avatar set-up data is not JSON (damaged or nested too deeply): "
                                    "run Avatar Set-up again") from None
        if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("version") != VERSION:
            raise InvalidInputError("avatar set-up data has an unknown format: run Avatar Set-up again")
        n, ks, kb = doc.get("n_vertices"), doc.get("ks"), doc.get("kb")
        pivot = doc.get("pivot")
        if (type(n) is not int or not 0 < n <= MAX_VERTICES or not isinstance(doc.get("mesh_fingerprint"), str)
                or not all(type(w) in (int, float) and 0 <= w <= MAX_STIFFNESS for w in (ks, kb)) or ks + kb <= 0
                or not (isinstance(pivot, list) and len(pivot) == 3
                        and all(type(v) in (int, float) and abs(v) <= MAX_MAGNITUDE for v in pivot))):
            raise InvalidInputError(f"avatar set-up data is malformed (n_vertices in 1..{MAX_VERTICES}, a text "
                                    f"fingerprint, finite ks and kb >= 0, a pivot of 3 numbers): run Avatar Set-up "
                                    "again")
        for name in ("handle", "fixed"):
            idx = doc.get(f"{name}_vertices")
            if not (isinstance(idx, list) and all(type(i) is int and 0 <= i < n for i in idx)):
                raise InvalidInputError(f"avatar set-up data has invalid {name} vertices: run Avatar Set-up again")
        handles, fixed = (np.asarray(doc[f"{name}_vertices"], dtype=np.int64).reshape(-1)
                          for name in ("handle", "fixed"))
        rig = cls(handles, fixed, n, doc["mesh_fingerprint"], np.asarray(pivot, dtype=np.float64),
                  float(ks), float(kb))
        if len(np.unique(handles)) != len(handles):
            raise InvalidInputError("avatar set-up data lists a handle twice: run Avatar Set-up again")
        followers = doc.get("followers", [])
        if not (isinstance(followers, list) and all(
                isinstance(f, list) and len(f) == 4 and all(type(i) is int and 0 <= i < n for i in f[:3])
                and type(f[3]) in (int, float) and 0 <= f[3] <= 1 for f in followers)):
            raise InvalidInputError("avatar set-up data has invalid followers: run Avatar Set-up again")
        if followers:
            rig.followers = np.array([f[:3] for f in followers], dtype=np.int64)
            rig.follower_weights = np.array([f[3] for f in followers], dtype=np.float64)
        return rig
