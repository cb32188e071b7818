"""Similarity transforms (rotation, uniform scale, translation): Umeyama's closed form and its use in ICP."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError


@dataclass(frozen=True)
class Similarity:
    """``x -> scale * rotation @ x + translation``."""

    scale: float = 1.0
    rotation: np.ndarray = None        # (3, 3), a proper rotation
    translation: np.ndarray = None     # (3,)

    def __post_init__(self):
        object.__setattr__(self, "rotation", np.eye(3) if self.rotation is None else np.asarray(self.rotation, float))
        object.__setattr__(self, "translation",
                           np.zeros(3) if self.translation is None else np.asarray(self.translation, float))

    def apply(self, points: np.ndarray) -> np.ndarray:
        """Transform ``points (N, 3)``."""
        return self.scale * np.asarray(points) @ self.rotation.T + self.translation

    def then(self, other: "Similarity") -> "Similarity":
        """The transform that applies ``self`` first and ``other`` second."""
        return Similarity(other.scale * self.scale, other.rotation @ self.rotation,
                          other.scale * other.rotation @ self.translation + other.translation)

    def inverse(self) -> "Similarity":
        rot = self.rotation.T
        return Similarity(1.0 / self.scale, rot, -(rot @ self.translation) / self.scale)

    def to_dict(self) -> dict:
        return {"scale": float(self.scale), "rotation": self.rotation.tolist(),
                "translation": self.translation.tolist()}

    @classmethod
    def from_dict(cls, doc: dict) -> "Similarity":
        try:
            sim = cls(float(doc["scale"]), np.asarray(doc["rotation"], float).reshape(3, 3),
                      np.asarray(doc["translation"], float).reshape(3))
        except (KeyError, TypeError, ValueError):
            raise InvalidInputError("similarity transform: expected scale, rotation (3x3), translation (3)") from None
        if not (sim.scale > 0 and np.all(np.isfinite(sim.rotation)) and np.all(np.isfinite(sim.translation))):
            raise InvalidInputError("similarity transform has a non-positive scale or non-finite values")
        return sim


def umeyama(source: np.ndarray, target: np.ndarray, weights: np.ndarray | None = None,
            with_scale: bool = True) -> Similarity:
    """Least-squares similarity taking ``source (N, 3)`` onto ``target (N, 3)`` (Umeyama 1991), weighted.

    Needs three or more non-collinear points with positive weight; raises InvalidInputError otherwise.
    """
    src = np.asarray(source, dtype=np.float64)
    dst = np.asarray(target, dtype=np.float64)
    if src.shape != dst.shape or src.ndim != 2 or src.shape[1] != 3:
        raise InvalidInputError("similarity fit needs two (N, 3) point sets of the same size")
    w = np.ones(len(src)) if weights is None else np.asarray(weights, dtype=np.float64)
    if np.count_nonzero(w > 0) < 3:
        raise InvalidInputError("a similarity transform needs at least 3 corresponding points")
    w = w / w.sum()
    mu_s, mu_d = w @ src, w @ dst
    xs, xd = src - mu_s, dst - mu_d
    cov = (xd * w[:, None]).T @ xs
    U, S, Vt = np.linalg.svd(cov)
    if S[1] < 1e-12 * max(S[0], 1e-300):
        raise InvalidInputError("the corresponding points are collinear: no unique rotation")
    D = np.eye(3)
    D[2, 2] = np.sign(np.linalg.det(U) * np.linalg.det(Vt)) or 1.0     # a rotation, not a reflection
    R = U @ D @ Vt
    var_s = w @ np.einsum("ij,ij->i", xs, xs)
    scale = float(np.trace(np.diag(S) @ D) / var_s) if with_scale else 1.0
    return Similarity(scale, R, mu_d - scale * R @ mu_s)
