"""Accessories (facial hair, hair, brows): mhclo fits, registration on a face, binding and following."""

from .binding import Binding, bind, topology_hash
from ..geometry.closest import Surface, vertex_normals
from .feature_points import choose_ld_points, group_vertices, st_pairs_from_groups
from .follow import AccessoryFollower
from .mhclo import MhcloFit, read_mhclo
from .registration import Registration, refine_similarity, register_accessory
from ..geometry.similarity import Similarity, umeyama

__all__ = ["Binding", "bind", "topology_hash", "Surface", "vertex_normals", "choose_ld_points", "group_vertices",
           "st_pairs_from_groups", "AccessoryFollower", "MhcloFit", "read_mhclo", "Registration",
           "refine_similarity", "register_accessory", "Similarity", "umeyama"]
