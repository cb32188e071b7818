"""Blender meshes <-> the core's PolyMesh: now in adapters/meshes.py; kept here for avatar.py's import until
avatar.py moves into adapters/ too."""

from .adapters.meshes import add_shape_keys, mesh_from_polymesh, polymesh_from_mesh  # noqa: F401
