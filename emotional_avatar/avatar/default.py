"""The default avatar: the MakeHuman base mesh (CC0) cut to head and neck, with eyeballs and
the 52 ARKit face units as sparse offsets, which polygons are the inside of the mouth (``mouth.py``), and
the teeth and tongue helpers' vertices, from which ``teeth.py`` makes the teeth, gums and tongue.

``build_default_avatar`` runs once at set-up (from the files ``assets.fetch`` extracted) and writes
``avatar/default_head.npz``; ``load_default_avatar`` reads and validates it at run time.
Units are the base mesh's: decimetres, +Z forward, +Y up, with the origin moved to the neck pivot (the
head's rotation centre), so that a head turn is a rotation of the object and not also a translation.
``origin_in_base`` says where that origin lies in base.obj.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..animation.rig import neck_pivot
from ..assets.paths import data_dir, require_file
from ..errors import InvalidInputError
from ..mesh import PolyMesh, read_obj, read_target
from .eyes import fit_sphere
from .mouth import mouth_interior

BODY_VERTEX_COUNT = 13380        # hm08: vertices 0..13379 are the skin, the rest helper geometry
#: helper geometry (dropped) that marks where the mouth is
MOUTH_HELPERS = ("helper-tongue", "helper-upper-teeth", "helper-lower-teeth")
NECK_BASE_Y = 5.75               # under the neck joint (5.89), above the shoulders (|x| < 0.8 here)
FORMAT_VERSION = 4        # 2: with the mouth's inside; 3: origin at the neck pivot; 4: with the mouth helpers
#: the npz's array of each helper's vertices, in the order ``teeth.mouth_parts`` takes them
MOUTH_HELPER_ARRAYS = {"helper-upper-teeth": "upper_teeth_helper", "helper-lower-teeth": "lower_teeth_helper",
                       "helper-tongue": "tongue_helper"}


@dataclass
class DefaultAvatar:
    """Head mesh, where its vertices came from in base.obj, eyeballs and face units."""

    head: PolyMesh
    base_index: np.ndarray              # (n,) index of each head vertex in base.obj
    eye_centres: np.ndarray             # (2, 3) left, right (the avatar's own left: +x)
    eye_radius: float
    face_units: dict[str, tuple[np.ndarray, np.ndarray]]   # ARKit name -> (head vertex idx, offsets)
    mouth_polygons: np.ndarray          # (m,) polygons inside the mouth (the bag behind the lips)
    origin_in_base: np.ndarray          # (3,) the head's origin (its neck pivot) in base.obj coordinates
    mouth_helpers: tuple[np.ndarray, np.ndarray, np.ndarray]   # (m, 3) upper teeth, lower teeth, tongue helpers

    def face_unit_dense(self, name: str) -> np.ndarray:
        """The face unit ``name`` as an (n, 3) displacement field on the head."""
        idx, delta = self.face_units[name]
        out = np.zeros_like(self.head.vertices)
        out[idx] = delta
        return out


def head_polygon_mask(vertices: np.ndarray, mesh: PolyMesh) -> np.ndarray:
    """Polygons of the body skin whose corners all lie above the neck base."""
    keep_vertex = np.zeros(len(vertices), dtype=bool)
    keep_vertex[:BODY_VERTEX_COUNT] = True
    keep_vertex &= vertices[:, 1] >= NECK_BASE_Y
    return np.logical_and.reduceat(keep_vertex[mesh.corner_verts], mesh.loop_starts)


def largest_component(mesh: PolyMesh) -> np.ndarray:
    """Polygon mask of the largest edge-connected piece (drops stray islands of the cut)."""
    poly_of_corner = np.repeat(np.arange(mesh.n_polygons), mesh.loop_totals)
    graph = coo_matrix((np.ones(len(poly_of_corner)), (poly_of_corner, mesh.corner_verts)),
                       shape=(mesh.n_polygons, mesh.n_vertices)).tocsr()
    adjacency = graph @ graph.T                       # polygons sharing a vertex
    _, labels = connected_components(adjacency, directed=False)
    return labels == np.bincount(labels).argmax()


def boundary_vertices(mesh: PolyMesh) -> np.ndarray:
    """Vertices on edges used by exactly one polygon."""
    ends = np.roll(np.arange(len(mesh.corner_verts)), -1)
    last = mesh.loop_starts + mesh.loop_totals - 1
    ends[last] = mesh.loop_starts                       # close each polygon's loop
    edges = np.sort(np.stack([mesh.corner_verts, mesh.corner_verts[ends]], axis=1), axis=1)
    unique, counts = np.unique(edges, axis=0, return_counts=True)
    return np.unique(unique[counts == 1])


def flatten_neck_cut(mesh: PolyMesh) -> None:
    """Move the neck's open boundary onto one plane (y = its lowest point): a clean cut in renders."""
    ring = boundary_vertices(mesh)
    ring = ring[mesh.vertices[ring, 1] < NECK_BASE_Y + 0.5]
    mesh.vertices[ring, 1] = mesh.vertices[ring, 1].min()


def _group_vertices(groups: dict, name: str) -> np.ndarray:
    return np.concatenate([np.arange(a, b + 1) for a, b in groups[name]])


def build_default_avatar(source_dir: Path | None = None, out_path: Path | None = None) -> Path:
    """Cut the head from base.obj, fit the eyeballs, remap the face units; write the npz."""
    source_dir = Path(source_dir or data_dir() / "makehuman")
    base = read_obj(require_file(source_dir / "base.obj", "MakeHuman base mesh"))
    groups = json.loads(require_file(source_dir / "basemesh_vertex_groups.json",
                                     "MakeHuman vertex groups").read_text())
    mask = head_polygon_mask(base.vertices, base)
    head, base_index = base.submesh(mask)
    head, kept = head.submesh(largest_component(head))
    base_index = base_index[kept]
    head.groups = {}
    flatten_neck_cut(head)
    origin = neck_pivot(head.vertices)
    head.vertices = head.vertices - origin

    eyes = [fit_sphere(base.vertices[_group_vertices(groups, g)]) for g in ("helper-l-eye", "helper-r-eye")]
    mouth_helpers = base.vertices[np.concatenate([_group_vertices(groups, g) for g in MOUTH_HELPERS])]
    mouth = np.flatnonzero(mouth_interior(head, mouth_helpers.min(axis=0) - origin, mouth_helpers.max(axis=0) - origin))
    helpers = {key: base.vertices[_group_vertices(groups, g)] - origin for g, key in MOUTH_HELPER_ARRAYS.items()}
    new_of_base = np.full(base.n_vertices, -1, dtype=np.int64)
    new_of_base[base_index] = np.arange(len(base_index))

    names, unit_vertex, unit_delta, unit_count = [], [], [], []
    for path in sorted((source_dir / "faceunits_arkit").glob("*.target")):
        idx, delta = read_target(path)
        on_head = new_of_base[idx] >= 0
        names.append(path.stem)
        unit_vertex.append(new_of_base[idx[on_head]])
        unit_delta.append(delta[on_head])
        unit_count.append(int(on_head.sum()))
    if not names:
        raise InvalidInputError(f"no face units (*.target) in {source_dir / 'faceunits_arkit'}")

    out_path = Path(out_path or data_dir() / "avatar" / "default_head.npz")
    out_path.parent.mkdir(parents=True, exist_ok=True)
    if (source_dir / "LICENSE.md").is_file():          # CC0 needs no notice; keep the provenance anyway
        shutil.copyfile(source_dir / "LICENSE.md", out_path.parent / "LICENSE-MakeHuman-CC0.md")
    np.savez_compressed(
        out_path, format_version=FORMAT_VERSION,
        vertices=head.vertices, loop_starts=head.loop_starts, loop_totals=head.loop_totals,
        corner_verts=head.corner_verts, corner_uvs=head.corner_uvs, base_index=base_index,
        origin_in_base=origin, eye_centres=np.array([c for c, _ in eyes]) - origin, eye_radius=np.mean([r for _, r in eyes]),
        unit_names=np.array(names), unit_count=np.array(unit_count),
        unit_vertex=np.concatenate(unit_vertex), unit_delta=np.concatenate(unit_delta), mouth_polygons=mouth, **helpers)
    return out_path


def load_default_avatar(path: Path | None = None) -> DefaultAvatar:
    """Load the default avatar written by set-up, checking every array (no pickle)."""
    path = require_file(Path(path or data_dir() / "avatar" / "default_head.npz"), "default avatar")
    try:
        with np.load(path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
    except (OSError, ValueError) as exc:
        raise InvalidInputError(f"default avatar {path} is unreadable ({exc}); run set-up again") from None
    if int(data.get("format_version", -1)) != FORMAT_VERSION:
        raise InvalidInputError(f"default avatar {path} has an unknown format; run set-up again")
    head = PolyMesh(data["vertices"], data["loop_starts"], data["loop_totals"],
                    data["corner_verts"], data["corner_uvs"])
    counts = data["unit_count"]
    if counts.sum() != len(data["unit_vertex"]) or data["unit_vertex"].max(initial=0) >= head.n_vertices:
        raise InvalidInputError(f"default avatar {path}: face units do not match the head")
    splits = np.cumsum(counts)[:-1]
    units = {str(n): (i, d) for n, i, d in zip(data["unit_names"], np.split(data["unit_vertex"], splits),
                                               np.split(data["unit_delta"], splits))}
    mouth = data["mouth_polygons"]
    if mouth.ndim != 1 or (len(mouth) and (mouth.min() < 0 or mouth.max() >= head.n_polygons)):
        raise InvalidInputError(f"default avatar {path}: mouth polygons do not match the head")
    origin = data["origin_in_base"]
    if origin.shape != (3,) or not np.isfinite(origin).all():
        raise InvalidInputError(f"default avatar {path}: its origin is not 3 finite numbers; run set-up again")
    return DefaultAvatar(head, data["base_index"], data["eye_centres"], float(data["eye_radius"]), units, mouth,
                         origin.astype(np.float64), _mouth_helpers(data, path))


def _mouth_helpers(data: dict, path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three helpers' vertices from the npz, each checked to be finite 3D points near the mouth."""
    helpers = []
    for key in MOUTH_HELPER_ARRAYS.values():
        points = data.get(key)
        if (points is None or points.ndim != 2 or points.shape[1] != 3 or len(points) < 8
                or not np.isfinite(points).all() or np.abs(points).max() > 10.0):
            raise InvalidInputError(f"default avatar {path}: its {key.replace('_', ' ')} is missing or damaged; "
                                    "run set-up again")
        helpers.append(points.astype(np.float64))
    return tuple(helpers)
