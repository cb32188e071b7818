"""The precomputed thin-shell deformation basis ``u = B u_H`` (Botsch & Sorkine 2008; Cho et al. 2015, Sec. 5)."""

from __future__ import annotations

import contextlib
import logging
import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from ..errors import InvalidInputError
from ..mesh import PolyMesh
from .laplacian import cotangent_laplacian, mass_matrix, mesh_triangles
from .regions import fixed_by_distance

log = logging.getLogger(__name__)

# Masses below this fraction of the mean (loose vertices, collapsed fans) are raised to it, so M^-1
# stays bounded (1e3 x the mean's inverse) and A stays well-conditioned; no vertex of a usable mesh
# (on the MakeHuman head the smallest is 0.006 of the mean) comes near it.
MASS_FLOOR = 1e-3

# If SuperLU still meets an exactly singular pivot (numerically collapsed geometry), A_ff is
# regularised by this fraction of its mean diagonal: a pull towards zero displacement, too weak
# to be seen on sound parts of the mesh.
REGULARISATION = 1e-9

# Store zero rows for fixed vertices too while at least this fraction of the vertices can move.
FULL_STORAGE_FRACTION = 0.75


def thin_shell_operator(V: np.ndarray, F: np.ndarray, ks: float, kb: float, mass: str = "voronoi") -> sp.csc_matrix:
    """SPD-form operator ``A = ks L + kb L M^-1 L (n, n)`` of ``-ks Δu + kb Δ²u = 0``.

    ``L`` is the PSD cotangent matrix, ``M`` the lumped mass divided by its mean, so ``ks / kb`` is
    measured in (mean vertex area) units and does not change with the mesh's scale or units.
    ``A`` is symmetric positive semi-definite; its null space is the constants on each component.
    """
    return _operator(cotangent_laplacian(V, F), V, F, ks, kb, mass)


def _operator(L: sp.csc_matrix, V, F, ks: float, kb: float, mass: str) -> sp.csc_matrix:
    m = mass_matrix(V, F, mass).diagonal()
    mean = m[m > 0].mean() if np.any(m > 0) else 1.0
    m = np.maximum(m / mean, MASS_FLOOR)
    A = ks * L + kb * (L @ sp.diags(1.0 / m) @ L)
    return sp.csc_matrix(A)


class DeformationBasis:
    """Linear map from handle displacements to displacements of every vertex.

    ``fit`` partitions the vertices into handles H (moved by the caller), fixed vertices (held
    still) and free vertices, factorises ``A_ff`` once and stores ``B = -A_ff^-1 A_fH``;
    ``apply(u_H)`` is then one dense float32 product per frame.

    Rule for unconstrained parts: a connected part (joined by non-zero cotangent weights; a loose
    vertex is a part of its own) that holds no handle and no fixed vertex has no defined
    deformation; its vertices are held still (added to the fixed set)
    and listed in ``unconstrained_``. Loose vertices thus get identity rows in the system: they stay
    where they are unless they are handles themselves.

    Parameters
    ----------
    ks, kb : stretching (membrane) and bending (thin-plate) weights; ``ks=0`` is the pure biharmonic
        (``igl.harmonic(..., k=2)``) solution. The default ``ks=0.1, kb=1`` bends smoothly and
        stiffens just enough to keep far regions from bulging.
    mass : "voronoi" or "barycentric" lumped mass.
    """

    def __init__(self, ks: float = 0.1, kb: float = 1.0, mass: str = "voronoi"):
        self.ks = ks
        self.kb = kb
        self.mass = mass

    # -- set-up ---------------------------------------------------------------------------------
    def fit(self, mesh: PolyMesh | tuple[np.ndarray, np.ndarray], handles, fixed=None,
            fixed_radius: float | None = None, followers=None) -> "DeformationBasis":
        """Factorise and compute the basis.

        Parameters
        ----------
        mesh : PolyMesh, or ``(V (n, 3) float64, F (m, 3) int64)``.
        handles : (h,) vertex indices, in the column order of ``u_H`` in :meth:`apply`.
        fixed : optional vertex indices held still (e.g. a vertex group).
        fixed_radius : optionally also hold still every vertex farther than this (geodesic) from
            all handles.
        followers : optionally ``(vertices (k,), leaders (k, 2), weights (k,))``: each of these vertices
            moves as the blend ``(1 - w) * first leader + w * second leader`` (a mouth bag made by
            ``mesh.closed_mouth`` follows its lips so, and never folds); they still take part in the
            shell's energy for the other vertices. Followers are free vertices; leaders are not followers.
        """
        if not (self.ks >= 0 and self.kb >= 0 and self.ks + self.kb > 0):
            raise InvalidInputError("ks and kb must be non-negative and not both zero")
        V, F = _vertices_and_triangles(mesh)
        n = len(V)
        handles = _indices(handles, n, "handle")
        if len(handles) == 0:
            raise InvalidInputError("at least one handle vertex is needed")
        if len(np.unique(handles)) != len(handles):
            raise InvalidInputError("a handle vertex is listed twice")
        still = np.zeros(n, dtype=bool)
        if fixed is not None:
            still[_indices(fixed, n, "fixed")] = True
        if fixed_radius is not None:
            still[fixed_by_distance(V, F, handles, fixed_radius)] = True
        still[handles] = False
        L = cotangent_laplacian(V, F)
        self.unconstrained_ = _unconstrained(L, handles, still)
        still[self.unconstrained_] = True
        if len(self.unconstrained_):
            log.info("%d vertices lie in parts without handles or fixed vertices: held still",
                     len(self.unconstrained_))

        is_handle = np.zeros(n, dtype=bool)
        is_handle[handles] = True
        free = np.flatnonzero(~still & ~is_handle)
        t0 = time.perf_counter()
        A = _operator(L, V, F, self.ks, self.kb, self.mass)
        t1 = time.perf_counter()
        block, factorise_seconds = _solve_block(A, free, handles)
        # where set-up time goes, for benchmarks and logs
        self.timings_ = {"operator": t1 - t0, "factorise": factorise_seconds,
                         "solve": time.perf_counter() - t1 - factorise_seconds}

        # rows_: every vertex that can move (free and handle), in vertex order. matrix_ stores the basis
        # rows of stored_rows_: all vertices (fixed rows zero) unless most are fixed. A full matrix lets
        # apply() write one product straight into the output; scattering rows costs ~30 % of the
        # product (0.45 of 1.55 ms at 44k x 100, measured), more than the zero rows of a small still region.
        self.n_vertices_ = n
        self.handles_ = handles
        self.fixed_ = np.flatnonzero(still)
        self.rows_ = np.flatnonzero(~still)
        full = len(self.rows_) >= FULL_STORAGE_FRACTION * n
        self.stored_rows_ = np.arange(n) if full else self.rows_
        B = np.zeros((len(self.stored_rows_), len(handles)), dtype=np.float32)
        row_of = np.full(n, -1, dtype=np.int64)
        row_of[self.stored_rows_] = np.arange(len(self.stored_rows_))
        B[row_of[free]] = block
        B[row_of[handles], np.arange(len(handles))] = 1.0      # handles reproduced exactly
        if followers is not None:
            _follow(B, row_of, *followers, n=n, free=free)
        self.matrix_ = B
        return self

    # -- per frame ------------------------------------------------------------------------------
    def apply(self, handle_displacements: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Displacements ``(n, 3) float32`` of all vertices for ``handle_displacements (h, 3)``.

        Array-only: one float32 matrix product (plus a row scatter when some vertices are fixed).
        Pass a preallocated ``out (n, 3) float32`` (fixed rows must hold zeros) to avoid allocation.
        """
        u_h = np.asarray(handle_displacements, dtype=np.float32)
        if u_h.shape != (len(self.handles_), 3):
            raise InvalidInputError(f"expected ({len(self.handles_)}, 3) handle displacements, got {u_h.shape}")
        if len(self.stored_rows_) == self.n_vertices_:
            if out is None:
                return self.matrix_ @ u_h
            np.matmul(self.matrix_, u_h, out=out)
            return out
        if out is None:
            out = np.zeros((self.n_vertices_, 3), dtype=np.float32)
        out[self.stored_rows_] = self.matrix_ @ u_h
        return out

    def rows(self, vertices: np.ndarray) -> np.ndarray:
        """Basis rows ``(k, h) float64`` of the given vertices (zero rows for fixed vertices)."""
        vertices = _indices(vertices, self.n_vertices_, "vertex")
        row_of = np.full(self.n_vertices_, -1, dtype=np.int64)
        row_of[self.stored_rows_] = np.arange(len(self.stored_rows_))
        out = np.zeros((len(vertices), len(self.handles_)))
        moving = row_of[vertices] >= 0
        out[moving] = self.matrix_[row_of[vertices[moving]]]
        return out

    def full_matrix(self) -> np.ndarray:
        """The whole basis ``(n, h) float32`` (zero rows for fixed vertices), e.g. to make shape keys."""
        full = np.zeros((self.n_vertices_, len(self.handles_)), dtype=np.float32)
        full[self.stored_rows_] = self.matrix_
        return full


def _follow(B: np.ndarray, row_of: np.ndarray, vertices, leaders, weights, n: int, free: np.ndarray) -> None:
    """Overwrite the follower rows of ``B`` with the blends of their leaders' rows (see ``fit``)."""
    vertices = _indices(vertices, n, "follower")
    leaders = _indices(np.asarray(leaders).reshape(-1), n, "leader").reshape(-1, 2)
    weights = np.asarray(weights, dtype=np.float64).reshape(-1)
    if not (len(vertices) == len(leaders) == len(weights)) or np.isin(leaders, vertices).any():
        raise InvalidInputError("followers need one pair of leaders and one weight each, and leaders that are "
                                "not followers")
    if not np.isin(vertices, free).all():
        raise InvalidInputError("a follower vertex is a handle or held still")
    lead = [np.where(row_of[leaders[:, k], None] >= 0, B[np.maximum(row_of[leaders[:, k]], 0)], 0.0)
            for k in range(2)]
    B[row_of[vertices]] = ((1.0 - weights)[:, None] * lead[0] + weights[:, None] * lead[1]).astype(B.dtype)


def _vertices_and_triangles(mesh) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(mesh, PolyMesh):
        return mesh.vertices, mesh_triangles(mesh)
    V, F = mesh
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    keep = (F[:, 0] != F[:, 1]) & (F[:, 1] != F[:, 2]) & (F[:, 2] != F[:, 0])
    return V, F[keep]


def _indices(values, n: int, what: str) -> np.ndarray:
    idx = np.asarray(values).ravel()
    if idx.size and not np.issubdtype(idx.dtype, np.integer):
        raise InvalidInputError(f"{what} indices must be integers")
    idx = idx.astype(np.int64)
    if idx.size and (idx.min() < 0 or idx.max() >= n):
        raise InvalidInputError(f"a {what} index is outside the mesh's {n} vertices")
    return idx


def _unconstrained(L: sp.csc_matrix, handles: np.ndarray, still: np.ndarray) -> np.ndarray:
    """Vertices whose stiffness-connected part holds no handle and no fixed vertex.

    Parts are found on the non-zero weights of L, not on mesh edges: a zero-area triangle joins its
    vertices by an edge but by no stiffness, and would otherwise leave a singular block.
    """
    weights = abs(L).tocsr()
    weights.data[weights.data <= 1e-12 * weights.data.max(initial=0.0)] = 0.0
    weights.eliminate_zeros()
    _, labels = connected_components(weights, directed=False)
    anchored = np.zeros(labels.max() + 1, dtype=bool)
    anchored[labels[handles]] = True
    anchored[labels[still]] = True
    return np.flatnonzero(~anchored[labels])


def one_blas_thread():
    """A context with BLAS on one thread (threadpoolctl ships with scikit-learn).

    SuperLU's many-column solve makes many small BLAS calls; OpenBLAS spreading each over threads that
    wait for a busy core made Add Default Accessories take 45.7 s instead of 2.9 s (bpy 4.5 module, 2 cores,
    two test suites and a Blender running; 0.80 s of SuperLU solves instead of 43.1 s; bench/NOTES.md has
    bench/accessories_speed.py's figures). On the 50k-vertex benchmark the solve took 2.7 s on one thread
    and 6.7 s on two, the factorisation 3.3 s and 2.2 s.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:               # the core without scikit-learn: BLAS as it is
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


def _solve_block(A: sp.csc_matrix, free: np.ndarray, handles: np.ndarray) -> tuple[np.ndarray, float]:
    """``-A_ff^-1 A_fH`` as a dense ``(n_free, h)`` block from one sparse LU factorisation, and the
    seconds the factorisation took."""
    if len(free) == 0:
        return np.zeros((0, len(handles))), 0.0
    A = A.tocsr()
    A_ff = A[free][:, free].tocsc()
    A_fh = A[free][:, handles].toarray()
    # A_ff is SPD here: every free vertex's part holds a constraint. scipy has no sparse Cholesky, so
    # SuperLU; measured on the 50k-vertex head bi-Laplacian, COLAMD gives 3x less fill than the
    # symmetric minimum-degree ordering (18.6M vs 55M non-zeros) and factorises 14x faster (1.7 s vs 24 s).
    # The block solve of all handle columns runs in SuperLU's C code.
    t0 = time.perf_counter()
    try:
        lu = splu(A_ff, permc_spec="COLAMD")
    except RuntimeError:          # "Factor is exactly singular"
        log.warning("deformation system singular; regularising it (degenerate geometry?)")
        shift = REGULARISATION * abs(A_ff.diagonal()).mean()
        lu = splu((A_ff + shift * sp.identity(A_ff.shape[0], format="csc")).tocsc(), permc_spec="COLAMD")
    seconds = time.perf_counter() - t0
    with one_blas_thread():           # the factorisation's big supernodes gain from threads; the solve loses
        block = lu.solve(-A_fh)
    if not np.all(np.isfinite(block)):
        raise InvalidInputError("the deformation system is singular (degenerate mesh?)")
    return block, seconds
