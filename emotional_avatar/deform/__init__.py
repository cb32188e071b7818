"""Linear thin-shell deformation: cotangent Laplacian, mass matrix and the precomputed basis u = B u_H."""

from .laplacian import cotangent_laplacian, mass_matrix, mesh_triangles
from .regions import components, fixed_by_distance
from .basis import DeformationBasis

__all__ = ["cotangent_laplacian", "mass_matrix", "mesh_triangles", "components", "fixed_by_distance",
           "DeformationBasis"]
