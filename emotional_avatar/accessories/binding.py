"""Binding of an accessory's LD points to a face: which face vertices each follows, saved and validated."""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from ..errors import InvalidInputError
from ..files import atomic_write, parse_json, read_json, write_text
from ..mesh import PolyMesh
from ..geometry.closest import Surface

RULES = ("vertex", "triangle")
MOTIONS = ("deform", "rigid")    # deform: thin-shell basis over the LD points; rigid: a rigid motion of them
SCHEMA = 1
MAX_VERTICES = 10_000_000       # bound on the stored vertex counts (a face of 20k, an accessory of 100k)
MAX_STIFFNESS = 1e6
MAX_MAGNITUDE = 1e6             # weights and offsets, in the face's units
MAX_NPZ_BYTES = 1 << 30


def _field(value, shape: tuple, what: str, kind: type) -> np.ndarray:
    """A list field of ``shape`` holding only ``kind`` (int: whole numbers; float: numbers), finite and bounded."""
    allowed = (int,) if kind is int else (int, float)
    try:
        flat = np.asarray(value, dtype=object)
    except (TypeError, ValueError):
        flat = None
    if (not isinstance(value, list) or flat is None or flat.shape != shape
            or not all(type(v) in allowed and abs(v) <= (MAX_VERTICES if kind is int else MAX_MAGNITUDE)
                       for v in flat.ravel())):
        raise InvalidInputError(f"accessory binding: '{what}' must be {'x'.join(map(str, shape))} "
                                f"{'whole numbers' if kind is int else 'numbers'} within bounds")
    return np.array(flat.tolist(), dtype=np.int64 if kind is int else np.float64).reshape(shape)


def topology_hash(mesh: PolyMesh) -> str:
    """SHA-256 of a mesh's vertex count and polygon corners (not its positions): changes when the
    mesh is re-topologised, stays when it is only deformed."""
    digest = hashlib.sha256()
    digest.update(np.int64(mesh.n_vertices).tobytes())
    digest.update(np.ascontiguousarray(mesh.loop_totals, dtype="<i8").tobytes())
    digest.update(np.ascontiguousarray(mesh.corner_verts, dtype="<i8").tobytes())
    return digest.hexdigest()


@dataclass
class Binding:
    """Each LD point of an accessory as three face vertices, weights and an offset (the mhclo form).

    ``rule="vertex"`` (Cho et al. 2015): the nearest face vertex, weights (1, 0, 0), offset along
    that vertex's normal, so the LD point sits at the skin's distance it had, right above the vertex.
    ``rule="triangle"``: the closest point on the closest triangle (barycentric weights) and the
    offset vector to the point, so the binding reproduces the point exactly at rest.
    Following is linear: the LD point moves by ``sum_j w_j u_face[v_j]`` (offsets keep their
    direction), i.e. ``S @ u_face`` with :meth:`selection_matrix`.
    """

    rule: str
    accessory_vertices: np.ndarray    # (k,) int64 LD point indices on the accessory
    face_vertices: np.ndarray         # (k, 3) int64
    weights: np.ndarray               # (k, 3) float64
    offsets: np.ndarray               # (k, 3) float64
    n_face_vertices: int
    face_topology: str
    n_accessory_vertices: int
    ks: float = 0.1                   # the accessory basis' weights, to rebuild it after loading
    kb: float = 1.0
    motion: str = "deform"            # "rigid": a prop that follows its contact points without bending

    def targets(self, face_vertices: np.ndarray) -> np.ndarray:
        """Where the LD points belong ``(k, 3)`` on a face with positions ``face_vertices (n, 3)``."""
        V = np.asarray(face_vertices, dtype=np.float64)
        if len(V) != self.n_face_vertices:
            raise InvalidInputError(f"the binding was made for a face with {self.n_face_vertices} vertices, "
                                    f"this one has {len(V)}")
        return np.einsum("kj,kjd->kd", self.weights, V[self.face_vertices]) + self.offsets

    def selection_matrix(self) -> sp.csr_matrix:
        """``S (k, n_face)``: LD-point displacement ``= S @ face displacement``."""
        k = len(self.accessory_vertices)
        return sp.csr_matrix((self.weights.ravel(), (np.repeat(np.arange(k), 3), self.face_vertices.ravel())),
                             shape=(k, self.n_face_vertices))

    def check_face(self, face: PolyMesh) -> None:
        """Raise InvalidInputError unless ``face`` has the vertex count and topology bound to."""
        if face.n_vertices != self.n_face_vertices:
            raise InvalidInputError(f"the face mesh has {face.n_vertices} vertices but the accessory was bound "
                                    f"to one with {self.n_face_vertices}: register the accessory again")
        if topology_hash(face) != self.face_topology:
            raise InvalidInputError("the face mesh's topology changed since the accessory was bound: "
                                    "register the accessory again")

    def check_accessory(self, accessory: PolyMesh) -> None:
        """Raise InvalidInputError unless ``accessory`` has the vertex count bound to."""
        if accessory.n_vertices != self.n_accessory_vertices:
            raise InvalidInputError(f"the accessory has {accessory.n_vertices} vertices but the binding is for "
                                    f"{self.n_accessory_vertices}")

    # -- persistence (JSON or npz; never pickle) ------------------------------------------------
    def to_dict(self) -> dict:
        return {"schema": SCHEMA, "kind": "accessory_binding", "rule": self.rule,
                "n_face_vertices": int(self.n_face_vertices), "face_topology": self.face_topology,
                "n_accessory_vertices": int(self.n_accessory_vertices),
                "accessory_vertices": self.accessory_vertices.tolist(),
                "face_vertices": self.face_vertices.tolist(), "weights": self.weights.tolist(),
                "offsets": self.offsets.tolist(), "ks": float(self.ks), "kb": float(self.kb),
                "motion": self.motion}

    @classmethod
    def from_dict(cls, doc: dict) -> "Binding":
        """Build from :meth:`to_dict` output, checking every field (InvalidInputError on any fault)."""
        if (not isinstance(doc, dict) or doc.get("kind") != "accessory_binding" or type(doc.get("schema")) is not int
                or doc["schema"] != SCHEMA):
            raise InvalidInputError("not an accessory binding (or an unknown version of one)")
        counts = {key: doc.get(key) for key in ("n_face_vertices", "n_accessory_vertices")}
        if not all(type(v) is int and 0 < v <= MAX_VERTICES for v in counts.values()):
            raise InvalidInputError(f"accessory binding: vertex counts must be whole numbers in 1..{MAX_VERTICES}")
        weights = {key: doc.get(key, default) for key, default in (("ks", 0.1), ("kb", 1.0))}
        if not all(type(v) in (int, float) and 0 <= v <= MAX_STIFFNESS for v in weights.values()):   # NaN fails too
            raise InvalidInputError(f"accessory binding: ks and kb must be finite numbers in [0, {MAX_STIFFNESS:g}]")
        if not (isinstance(doc.get("rule"), str) and isinstance(doc.get("face_topology"), str)
                and len(doc["face_topology"]) == 64):
            raise InvalidInputError("accessory binding: 'rule' and 'face_topology' (a SHA-256) must be text")
        points = doc.get("accessory_vertices")
        k = len(points) if isinstance(points, list) else -1
        if not 0 <= k <= counts["n_accessory_vertices"]:
            raise InvalidInputError("accessory binding: 'accessory_vertices' must list at most one index per "
                                    "accessory vertex")
        binding = cls(doc["rule"], _field(points, (k,), "accessory_vertices", int),
                      _field(doc.get("face_vertices"), (k, 3), "face_vertices", int),
                      _field(doc.get("weights"), (k, 3), "weights", float),
                      _field(doc.get("offsets"), (k, 3), "offsets", float),
                      counts["n_face_vertices"], doc["face_topology"], counts["n_accessory_vertices"],
                      float(weights["ks"]), float(weights["kb"]), doc.get("motion", "deform"))
        binding.validate()
        return binding

    @classmethod
    def from_json(cls, text: str) -> "Binding":
        """Build from JSON text (e.g. a Text datablock), bounded like a file (``files.parse_json``)."""
        return cls.from_dict(parse_json(text, "accessory binding"))

    def validate(self) -> None:
        """Raise InvalidInputError when fields disagree in size or point outside their meshes."""
        k = len(self.accessory_vertices)
        if self.rule not in RULES:
            raise InvalidInputError(f"accessory binding: unknown rule {self.rule!r}")
        if not isinstance(self.motion, str) or self.motion not in MOTIONS:
            raise InvalidInputError(f"accessory binding: motion must be one of {', '.join(MOTIONS)}")
        if not (self.face_vertices.shape == self.weights.shape == self.offsets.shape == (k, 3)):
            raise InvalidInputError("accessory binding: arrays differ in length")
        if k and (self.face_vertices.min() < 0 or self.face_vertices.max() >= self.n_face_vertices):
            raise InvalidInputError("accessory binding: a face vertex index is outside the bound face")
        if k and (self.accessory_vertices.min() < 0 or self.accessory_vertices.max() >= self.n_accessory_vertices):
            raise InvalidInputError("accessory binding: an accessory vertex index is outside the accessory")
        if not (np.all(np.isfinite(self.weights)) and np.all(np.isfinite(self.offsets))):
            raise InvalidInputError("accessory binding: non-finite weights or offsets")
        if not (np.isfinite(self.ks) and np.isfinite(self.kb) and self.ks >= 0 and self.kb >= 0
                and self.ks + self.kb > 0):
            raise InvalidInputError("accessory binding: ks and kb must be finite and non-negative, not both zero")

    def save(self, path: str | os.PathLike, inputs=()) -> None:
        """Write as ``.json`` or ``.npz`` (chosen by the file name), atomically (``files.atomic_write``;
        never over one of ``inputs``)."""
        path = Path(path)
        doc = self.to_dict()
        if path.suffix == ".npz":
            with atomic_write(path, "wb", inputs, "binding") as handle:
                np.savez_compressed(handle, **{k: np.asarray(v) for k, v in doc.items()})
        else:
            write_text(path, json.dumps(doc), inputs, "binding")

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Binding":
        """Read a binding written by :meth:`save`, validating it."""
        path = Path(path)
        if path.suffix != ".npz":
            return cls.from_dict(read_json(path, "accessory binding"))
        try:
            with zipfile.ZipFile(path) as archive:
                unpacked = sum(info.file_size for info in archive.infolist())
            if unpacked > MAX_NPZ_BYTES:
                raise InvalidInputError(f"accessory binding {path} unpacks to {unpacked / 1e6:.0f} MB, more than "
                                        f"{MAX_NPZ_BYTES / 1e6:.0f} MB")
            with np.load(path, allow_pickle=False) as npz:
                doc = {k: npz[k].tolist() for k in npz.files}
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
            raise InvalidInputError(f"cannot read accessory binding {path}: {str(exc).splitlines()[0]}") from None
        return cls.from_dict(doc)


def bind(face: PolyMesh, surface: Surface, points: np.ndarray, accessory_vertices: np.ndarray,
         n_accessory_vertices: int, rule: str = "triangle", clearance: float | None = None) -> Binding:
    """Bind accessory points ``points (k, 3)`` (already aligned to the face) to ``face``.

    ``surface`` is the face's :class:`Surface` (built once by the caller and shared).
    ``clearance=None`` keeps each point's own height above the skin (an accessory that already fits);
    a number puts every bound point that high above the skin along the normal, so that an accessory
    made for another face conforms to this one (the paper's "pulled to the face").
    """
    if rule not in RULES:
        raise InvalidInputError(f"unknown binding rule {rule!r} (choose from {', '.join(RULES)})")
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    k = len(points)
    if rule == "vertex":
        vertex, _ = surface.nearest_vertex(points)
        normal = surface.normals[vertex]
        height = np.einsum("ij,ij->i", points - surface.V[vertex], normal)
        if clearance is not None:
            height = np.full(k, float(clearance))
        face_vertices = np.repeat(vertex[:, None], 3, axis=1)
        weights = np.tile([1.0, 0.0, 0.0], (k, 1))
        offsets = height[:, None] * normal
    else:
        hit = surface.closest(points)
        face_vertices = surface.F[hit.triangle]
        weights = hit.weights
        offsets = points - hit.point
        if clearance is not None:
            normal = np.einsum("ij,ijd->id", weights, surface.normals[face_vertices])
            normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
            offsets = float(clearance) * normal
    return Binding(rule, np.asarray(accessory_vertices, dtype=np.int64), face_vertices, weights, offsets,
                   face.n_vertices, topology_hash(face), int(n_accessory_vertices))
