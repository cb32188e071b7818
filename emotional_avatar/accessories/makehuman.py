"""MakeHuman assets (CC0 proxies: hair, brows, lashes, hats, glasses): read the ``.obj`` + ``.mhclo`` (+ ``.mhmat``),
place them exactly on a MakeHuman-topology face, or give the rough placement registration starts from on any other.

A ``.mhclo`` places every proxy vertex by three base-mesh (hm08) vertices, weights and an offset. A face
made from that base mesh (the default avatar is its head-and-neck cut) knows, for each of its vertices,
which base vertex it is (``base_index``); base vertices the face lacks (the ponytail's back, the lashes'
helper geometry) come from base.obj moved by the similarity that takes base.obj's copy of the face onto
the face, so a moved or resized avatar still gets its asset exactly.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..geometry.closest import Surface
from ..geometry.similarity import Similarity, umeyama
from ..mesh import PolyMesh, read_obj
from .binding import topology_hash
from .mhclo import MhcloFit, read_mhclo

BODY_VERTEX_COUNT = 13380       # hm08: vertices 0..13379 are the skin, the rest helper geometry
MAX_MHMAT_BYTES = 1 << 20

# The kind of asset from the words of its name (MakeHuman's folders: hair, eyebrows, eyelashes, ...)
KIND_WORDS = (("eyebrow", "eyebrows"), ("eyelash", "eyelashes"), ("teeth", "teeth"), ("tongue", "tongue"),
              ("glasses", "glasses"), ("spectacle", "glasses"), ("hat", "hat"), ("helmet", "hat"),
              ("cap", "hat"), ("earring", "earring"), ("beard", "beard"), ("moustache", "moustache"),
              ("mustache", "moustache"))


@dataclass
class MakeHumanAsset:
    """A MakeHuman proxy: its mesh as shipped, its fit to the base mesh and its material settings."""

    name: str
    mesh: PolyMesh              # as in the .obj (base-mesh coordinates: decimetres, +Y up, +Z forward)
    fit: MhcloFit
    material: dict = field(default_factory=dict)    # .mhmat settings: key -> text (e.g. diffuseColor)

    @property
    def kind(self) -> str:
        """"eyebrows", "eyelashes", "hat", "glasses", ... or "hair" (MakeHuman's most common proxy)."""
        lowered = self.name.lower()
        return next((kind for word, kind in KIND_WORDS if word in lowered), "hair")

    def colour(self, default=(0.08, 0.05, 0.03)) -> tuple[float, float, float]:
        """The .mhmat's diffuse colour (linear RGB in [0, 1]), or ``default`` when it has none or only
        tints a texture (MakeHuman hair: white times the texture, which is not read here)."""
        try:
            rgb = tuple(float(v) for v in self.material.get("diffuseColor", "").split()[:3])
        except ValueError:
            return default
        if len(rgb) != 3 or not all(0.0 <= v <= 1.0 for v in rgb):
            return default
        return default if "diffuseTexture" in self.material and min(rgb) > 0.9 else rgb


def read_mhmat(path: str | os.PathLike) -> dict:
    """The ``key value...`` lines of a ``.mhmat`` file as a dict of text (comments and blanks skipped)."""
    path = Path(path)
    try:
        if path.stat().st_size > MAX_MHMAT_BYTES:
            raise InvalidInputError(f"{path} is larger than a material file can be")
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise InvalidInputError(f"cannot read material file {path}: {exc.strerror}") from None
    settings = {}
    for line in lines:
        parts = line.split(None, 1)
        if parts and not parts[0].startswith("#"):
            settings[parts[0]] = parts[1].strip() if len(parts) > 1 else ""
    return settings


def asset_files(path: str | os.PathLike) -> tuple[Path, Path, Path | None]:
    """``(obj, mhclo, mhmat or None)`` for an asset named by any one of its files (same folder, same stem).

    The .mhclo's own ``obj_file`` line wins over the stem when present.
    """
    path = Path(path)
    stem = path.with_suffix("")
    mhclo = stem.with_suffix(".mhclo")
    if not mhclo.is_file():
        raise InvalidInputError(f"no .mhclo file beside {path} (looked for {mhclo.name})")
    obj = stem.with_suffix(".obj")
    for line in mhclo.read_text(encoding="utf-8", errors="replace").splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[0] == "obj_file":
            named = mhclo.parent / Path(parts[1]).name       # the name only: never outside the asset's folder
            obj = named if named.is_file() else obj
    if not obj.is_file():
        raise InvalidInputError(f"no .obj file for {mhclo.name} (looked for {obj.name})")
    mhmat = stem.with_suffix(".mhmat")
    return obj, mhclo, mhmat if mhmat.is_file() else None


def read_asset(path: str | os.PathLike) -> MakeHumanAsset:
    """Read a MakeHuman asset from its .obj, .mhclo or .mhmat path; checks that the fit matches the mesh."""
    obj, mhclo, mhmat = asset_files(path)
    mesh = read_obj(obj)
    fit = read_mhclo(mhclo)
    if fit.n_vertices != mesh.n_vertices:
        raise InvalidInputError(f"{mhclo.name} fits {fit.n_vertices} vertices but {obj.name} has {mesh.n_vertices}")
    material = read_mhmat(mhmat) if mhmat else {}
    return MakeHumanAsset(fit.name or obj.stem, mesh, fit, material)


@lru_cache(maxsize=4)
def _base(base_path: str) -> tuple[np.ndarray, str, str]:
    base = read_obj(base_path)
    body, _ = base.submesh(np.logical_and.reduceat(base.corner_verts < BODY_VERTEX_COUNT, base.loop_starts))
    return base.vertices, topology_hash(base), topology_hash(body)


@lru_cache(maxsize=4)
def _default_head(npz_path: str) -> tuple[str, np.ndarray]:
    from ..avatar.default import load_default_avatar

    avatar = load_default_avatar(Path(npz_path))
    return topology_hash(avatar.head), avatar.base_index


def makehuman_index(face: PolyMesh, base_path: str | os.PathLike, default_head: str | os.PathLike | None = None
                    ) -> np.ndarray | None:
    """``(n,) int64`` base.obj vertex of each face vertex when ``face`` has MakeHuman topology, else None.

    Recognised: the default avatar's head (same topology as its npz), the whole base mesh, and its body
    without the helper geometry.
    """
    topology = topology_hash(face)
    if default_head is not None and Path(default_head).is_file():
        head_topology, base_index = _default_head(str(default_head))
        if topology == head_topology:
            return base_index.copy()
    base_vertices, base_topology, body_topology = _base(str(base_path))
    if topology == base_topology or topology == body_topology:
        return np.arange(face.n_vertices, dtype=np.int64)
    return None


def base_positions(face_vertices: np.ndarray, base_index: np.ndarray, base_rest: np.ndarray) -> np.ndarray:
    """Base-mesh positions ``(N, 3)`` for a MakeHuman-topology face: the face's own where it has them,
    base.obj's moved by the similarity (base.obj's copy of the face -> the face) elsewhere."""
    V = np.asarray(face_vertices, dtype=np.float64)
    to_face = umeyama(base_rest[base_index], V)
    positions = to_face.apply(base_rest)
    positions[base_index] = V
    return positions


def place_exactly(asset: MakeHumanAsset, face_vertices: np.ndarray, base_index: np.ndarray,
                  base_rest: np.ndarray) -> np.ndarray:
    """The asset's vertices ``(k, 3)`` where its .mhclo puts them on this MakeHuman-topology face."""
    return asset.fit.apply(base_positions(face_vertices, base_index, base_rest))


def rough_placement(asset: MakeHumanAsset, face: PolyMesh, base_rest: np.ndarray) -> Similarity:
    """A similarity taking the asset (as fitted to base.obj) near its place on another face.

    Both heads must look along +Z with +Y up (the core's frame). The landmarks found from the geometry
    (nose tip, top of the head, chin, the head's centre and width) of the MakeHuman head and of the
    face are paired; registration refines from there.
    """
    from .default.landmarks import find_landmarks

    base_head = base_rest[:BODY_VERTEX_COUNT]
    base_head = base_head[base_head[:, 1] >= base_rest[:BODY_VERTEX_COUNT, 1].max() - 2.75]   # head and neck
    return umeyama(_landmark_points(find_landmarks(base_head)), _landmark_points(find_landmarks(face.vertices)))


def _heights_on_base(points: np.ndarray, base: PolyMesh) -> np.ndarray:
    """Signed heights ``(k,)`` of ``points`` above the MakeHuman body's skin (base.obj without its helpers)."""
    from ..deform import mesh_triangles
    body, _ = base.submesh(np.logical_and.reduceat(base.corner_verts < BODY_VERTEX_COUNT, base.loop_starts))
    return Surface(body.vertices, mesh_triangles(body)).closest(points).signed_distance


def _landmark_points(marks) -> np.ndarray:
    centre = marks.centre
    side = np.array([marks.half_width, 0.0, 0.0])
    chin = np.array([marks.nose_tip[0], marks.chin_y, marks.nose_tip[2]])
    return np.array([marks.nose_tip, marks.top, chin, centre - side, centre + side])


def fit_asset(face: PolyMesh, asset: MakeHumanAsset, base: PolyMesh, base_index: np.ndarray | None,
              motion: str = "deform", rule: str = "triangle"):
    """Place ``asset`` on ``face`` and bind it: exactly by its .mhclo when ``base_index`` is known (a
    MakeHuman-topology face, :func:`makehuman_index`), else by registration from :func:`rough_placement`.

    ``base`` is MakeHuman's base mesh (base.obj). Returns the :class:`Registration`; its report says
    ``"placement": "mhclo"`` or ``"registration"``.
    """
    from .registration import register_accessory

    base_rest = np.asarray(base.vertices, dtype=np.float64)
    if asset.fit.refs.max() >= len(base_rest):
        raise InvalidInputError(f"{asset.name} refers to base vertex {int(asset.fit.refs.max())}, but the base "
                                f"mesh has {len(base_rest)}: not a MakeHuman hm08 asset")
    mesh = asset.mesh
    label = f"{asset.kind} {asset.name}"          # the kind picks the contact fit and the motion
    if base_index is not None:
        placed = PolyMesh(place_exactly(asset, face.vertices, base_index, base_rest), mesh.loop_starts,
                          mesh.loop_totals, mesh.corner_verts, mesh.corner_uvs)
        reg = register_accessory(face, placed, rule=rule, refine=False, name=label, motion=motion)
        reg.report["placement"] = "mhclo"
        return reg
    on_base = PolyMesh(asset.fit.apply(base_rest), mesh.loop_starts, mesh.loop_totals, mesh.corner_verts,
                       mesh.corner_uvs)
    initial = rough_placement(asset, face, base_rest)
    # how high each vertex sits above MakeHuman's skin, kept on this face (scaled like the asset): the LD
    # deformation then reshapes the asset to a head of other proportions, as MakeHuman's own offsets would
    heights = initial.scale * _heights_on_base(on_base.vertices, base)
    reg = register_accessory(face, on_base, rule=rule, name=label, motion=motion, initial=initial, conform=heights)
    reg.report["placement"] = "registration"
    return reg
