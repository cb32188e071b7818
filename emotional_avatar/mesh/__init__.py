"""Polygon meshes as numpy arrays (Blender-like layout), their file formats and helpers."""

from .polymesh import PolyMesh
from .obj import read_obj, write_obj
from .targets import read_target

__all__ = ["PolyMesh", "read_obj", "write_obj", "read_target"]
