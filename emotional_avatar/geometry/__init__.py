"""Geometry shared by several concerns: similarity transforms (Umeyama fit)."""

from .similarity import Similarity, umeyama

__all__ = ["Similarity", "umeyama"]
