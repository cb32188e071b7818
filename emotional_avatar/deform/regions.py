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
