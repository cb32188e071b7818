"""Geometry shared by several concerns: similarity transforms (Umeyama fit), ray / triangle intersection."""

from .similarity import Similarity, umeyama

__all__ = ["Similarity", "umeyama"]
