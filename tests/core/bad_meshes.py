"""Test helper: a small mesh with every kind of bad geometry."""

import numpy as np

from emotional_avatar.mesh import PolyMesh


def bad_mesh():
    """A quad, a pentagon that repeats a vertex, slivers, a duplicated vertex, a collapsed triangle,
    a triangle repeating an index and a loose vertex: three parts (main piece, collapsed triangle,
    loose vertex)."""
    V = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 1.5, 0],   # quad + pentagon cap
                  [2, 0, 0], [3, 0, 0], [2.5, 1e-13, 0],                     # sliver
                  [2, 0, 0],                                                  # duplicate of 5
                  [4, 0, 0], [4, 0, 0], [4, 0, 0],                            # zero area
                  [9, 9, 9]], dtype=float)                                    # loose
    polys = [[0, 1, 2, 3], [3, 2, 4, 4, 0], [5, 6, 7], [8, 6, 7], [9, 10, 11], [1, 5, 8], [2, 2, 1]]
    return PolyMesh.from_polygons(V, polys)
