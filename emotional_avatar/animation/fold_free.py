"""Set-up's last check: no expression key folds the skin; where one does, the shell is stiffened.

The thin-shell weights (ks = 0.1, kb = 1) bend smoothly on every head tried but one: a face-only mask
whose mouth bag was cut off 4-5 cm behind the lips. There "EA detail mouth open" at 1.0 inverted
2 triangles inside the lower lip's corners, which the truncated bag carried 3 mm less far than on the
whole head. A stiffer membrane (ks = 0.2) carries the corners along with the lips and folds none.
Raising ks for every head would change every head's keys, so the stiffer shell is only used where the
default one folds: set-up fits the basis, applies every key at 1.0, and while a key inverts a triangle
it fits again with ks doubled, at most ``STIFFEN_STEPS`` times and only while that folds fewer. The rig
keeps the ks it used, so a basis rebuilt later is the same one.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..deform import quality
from ..mesh import PolyMesh
from .patterns import shape_key_offsets
from .rig import AvatarRig

#: doublings of ks tried after the rig's own (0.1 -> 0.2 -> 0.4 -> 0.8); past that the membrane flattens
#: expressions visibly, and the least-folded fit is kept and reported
STIFFEN_STEPS = 3


@dataclass
class FoldFreeFit:
    """The basis set-up writes, its keys' offsets, and what was folded on the way."""

    rig: AvatarRig
    basis: object
    offsets: dict[str, np.ndarray]
    first_ks: float                    # the ks set-up tried first (the rig's own)
    first_folds: dict[str, int]        # key -> inverted triangles at first_ks (empty: none folded)
    folds: dict[str, int]              # the same at the ks kept, rig.ks (empty: none folded)

    @property
    def stiffened(self) -> bool:
        return self.rig.ks != self.first_ks


def folded_keys(mesh: PolyMesh, offsets: dict[str, np.ndarray], triangles: np.ndarray | None = None) -> dict[str, int]:
    """Key name -> number of triangles it inverts or collapses at 1.0 (keys folding none left out);
    ``triangles`` is ``mesh.triangulate()[0]`` when the caller has it."""
    rest = mesh.vertices
    triangles = mesh.triangulate()[0] if triangles is None else triangles
    counts = {name: len(quality.inverted_triangles(rest, rest + offset, triangles))
              for name, offset in offsets.items()}
    return {name: count for name, count in counts.items() if count}


def fit_fold_free(rig: AvatarRig, mesh: PolyMesh, patterns: dict[str, np.ndarray],
                  steps: int = STIFFEN_STEPS) -> FoldFreeFit:
    """Fit ``rig``'s basis and its keys (``patterns``: key name -> handle pattern); stiffen while a key folds.

    Stops at the first fit that folds nothing, or as soon as a stiffer shell folds no fewer triangles than
    the last (the folds then come from the handles, not the shell: each further fit would only cost time, and
    on a 70k-vertex head one costs seconds); returns the fit folding the fewest.
    """
    triangles = mesh.triangulate()[0]

    def fit(trial: AvatarRig, first_folds=None) -> FoldFreeFit:
        basis = trial.fit_basis(mesh)
        offsets = shape_key_offsets(basis, patterns)
        folds = folded_keys(mesh, offsets, triangles)
        return FoldFreeFit(trial, basis, offsets, rig.ks, folds if first_folds is None else first_folds, folds)

    best = fit(rig)
    for _ in range(steps):
        if not best.folds:
            break
        candidate = fit(replace(rig, ks=best.rig.ks * 2.0 if best.rig.ks > 0 else 0.1 * rig.kb), best.first_folds)
        if sum(candidate.folds.values()) >= sum(best.folds.values()):
            break
        best = candidate
    return best
