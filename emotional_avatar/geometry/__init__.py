"""Geometry shared by several concerns: similarity transforms (Umeyama fit), ray / triangle intersection,
closest points on a surface."""

from .similarity import Similarity, umeyama

__all__ = ["Similarity", "umeyama"]
