"""Vertex regions on a triangle mesh: connected components and the far-away region held still."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, dijkstra

from ..errors import InvalidInputError


def edge_graph(n: int, F: np.ndarray, V: np.ndarray | None = None) -> sp.csr_matrix:
    """Symmetric vertex adjacency ``(n, n)``; edge weights are lengths when ``V`` is given, else 1."""
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    i = np.concatenate([F[:, 0], F[:, 1], F[:, 2]])
    j = np.concatenate([F[:, 1], F[:, 2], F[:, 0]])
    if V is None:
        w = np.ones(len(i))
    else:
        # a zero-length edge would read as "no edge" in a sparse graph: keep it just above zero
        w = np.maximum(np.linalg.norm(V[i] - V[j], axis=1), 1e-300)
    g = sp.coo_matrix((w, (i, j)), shape=(n, n)).tocsr()
    g = g.maximum(g.T)
    return g


def edge_list_graph(n: int, edges: np.ndarray, V: np.ndarray | None = None) -> sp.csr_matrix:
    """Symmetric vertex adjacency ``(n, n)`` of an edge list ``(e, 2)``; lengths as weights when ``V`` is given."""
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    i, j = edges[:, 0], edges[:, 1]
    w = np.ones(len(i)) if V is None else np.maximum(np.linalg.norm(V[i] - V[j], axis=1), 1e-300)
    g = sp.coo_matrix((w, (i, j)), shape=(n, n)).tocsr()
    return g.maximum(g.T)


def shortest_path(graph: sp.csr_matrix, start: int, end: int, banned: np.ndarray | None = None) -> np.ndarray | None:
    """Vertex indices (k,) int64 of the shortest path ``start`` -> ``end`` in ``graph``, avoiding the ``banned``
    vertices (mask), or None when there is none."""
    if banned is not None and banned.any():
        keep = sp.diags((~banned).astype(float))
        graph = keep @ graph @ keep
    _, predecessors = dijkstra(graph, directed=False, indices=start, return_predecessors=True)
    if predecessors[end] < 0:
        return None
    path = [end]
    while path[-1] != start:
        path.append(int(predecessors[path[-1]]))
    return np.array(path[::-1], dtype=np.int64)


def components(n: int, F: np.ndarray) -> np.ndarray:
    """Connected-component label ``(n,) int64`` of each vertex; a loose vertex is a component of its own."""
    _, labels = connected_components(edge_graph(n, F), directed=False)
    return labels.astype(np.int64)


def fixed_by_distance(V: np.ndarray, F: np.ndarray, handles: np.ndarray, radius: float) -> np.ndarray:
    """Vertices farther than ``radius`` (geodesic, along mesh edges) from every handle.

    Geodesic rather than straight-line distance, so that e.g. the lower lip is not "near" an upper
    lip handle. Vertices unreachable from any handle (other components) count as far.
    Returns sorted vertex indices ``(k,) int64``.
    """
    handles = np.unique(np.asarray(handles, dtype=np.int64))
    if len(handles) == 0:
        raise InvalidInputError("at least one handle vertex is needed")
    if not radius > 0:
        raise InvalidInputError("the fixed-region radius must be positive")
    dist = dijkstra(edge_graph(len(V), F, V), directed=False, indices=handles, min_only=True, limit=radius * 1.0001)
    return np.flatnonzero(~(dist <= radius)).astype(np.int64)


def open_cuts(V: np.ndarray, F: np.ndarray, openings, radius: float,
              handles: np.ndarray | None = None, handle_margin: float = 0.0,
              forward: np.ndarray | None = None) -> np.ndarray:
    """Vertices of the mesh's open boundaries that are cuts, not openings of the face.

    ``openings`` holds each opening's handle points (a list of (k, 3) arrays: the lips, each eye; one
    (k, 3) array is one opening). A boundary loop is an opening (a mouth slit, an eye hole) when most of it
    lies within ``radius`` of those points, or, given the face's ``forward`` axis, when it lies behind one
    of them: seen from the front its centre is inside the opening and it is not much wider (a face mask's
    mouth bag, cut off deep behind the lips, where the bag is 1.8 times as wide as the lips' opening). Every other loop is where the mesh was cut off a body (a neck, a
    mask's rim) and is held still, so the cut never moves; except within ``handle_margin`` (along the mesh)
    of a ``handles`` vertex: a mask cut along the jaw carries the chin's handle, and a rim held still right
    beside a moving handle would fold.
    Returns sorted vertex indices ``(m,) int64``.
    """
    from scipy.spatial import cKDTree

    from .quality import boundary_loops

    V = np.asarray(V, dtype=np.float64)
    groups = [np.asarray(g, dtype=np.float64).reshape(-1, 3) for g in
              ([openings] if isinstance(openings, np.ndarray) else openings)]
    groups = [g for g in groups if len(g)]
    loops = boundary_loops(F)
    if not loops or not groups:
        return np.zeros(0, dtype=np.int64)
    near = cKDTree(np.concatenate(groups))
    cuts = [loop for loop in loops if np.mean(near.query(V[loop])[0] <= radius) < 0.5
            and not (forward is not None and any(_behind(V[loop], g, forward) for g in groups))]
    if not cuts:
        return np.zeros(0, dtype=np.int64)
    cut = np.unique(np.concatenate(cuts)).astype(np.int64)
    if handles is not None and len(handles) and handle_margin > 0:
        dist = dijkstra(edge_graph(len(V), F, V), directed=False, indices=np.unique(handles), min_only=True,
                        limit=handle_margin)
        cut = cut[~(dist[cut] <= handle_margin)]
    return cut


#: a loop behind an opening is at most this many times as wide as the opening (seen from the front)
BEHIND_WIDTH = 2.5


def _behind(loop: np.ndarray, opening: np.ndarray, forward: np.ndarray) -> bool:
    """Seen along ``forward``, the loop's centre falls inside the opening (within its points' radius about
    their centre) and the loop is at most ``BEHIND_WIDTH`` times as wide; and it lies behind the opening."""
    forward = np.asarray(forward, dtype=np.float64) / np.linalg.norm(forward)
    flat = lambda x: x - np.outer(x @ forward, forward)          # noqa: E731  (drop the depth)
    centre = opening.mean(axis=0)
    size = np.linalg.norm(flat(opening - centre), axis=1).max()
    middle = loop.mean(axis=0)
    width = np.linalg.norm(flat(loop - middle), axis=1).max()
    inside = np.linalg.norm(flat((middle - centre)[None]))[()] <= size
    return bool(size > 0 and inside and width <= BEHIND_WIDTH * size and (middle - centre) @ forward < 0)
