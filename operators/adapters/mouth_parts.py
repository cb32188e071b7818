"""The default avatar's teeth, gums and tongue in Blender: made by the core, bound to the face as rigid props.

Each part is an accessory like any other (a mesh child of the head with its binding), so set-up gives it
the "EA ..." keys, live mode and bakes move it, and the head turn hooks it (``head_turn._child_weights``):
the upper teeth and gums with the skull, the lower teeth, gums and tongue with the jaw (``avatar/jaw.py``).
"""

from __future__ import annotations

import json

import numpy as np
import bpy
from mathutils import Matrix

from ...emotional_avatar.avatar.jaw import jaw_skin, rigid_binding, skull_skin
from ...emotional_avatar.avatar.teeth import mouth_parts
from .accessory_binding import BINDING_PROP
from .materials import make_gum_material, make_teeth_material, make_tongue_material
from .meshes import mesh_from_polymesh, polymesh_from_mesh

MOUTH_PART_PROP = "emotional_avatar_mouth_part"     # "upper", "lower" or "tongue": what a part is
PART_NAMES = {"upper": "Upper Teeth", "lower": "Lower Teeth", "tongue": "Tongue"}
#: each polygon group's material (its name, and how to make it when the file has none of that name)
PART_MATERIALS = {"teeth": ("Avatar Teeth", make_teeth_material), "gums": ("Avatar Gums", make_gum_material),
                  "tongue": ("Avatar Tongue", make_tongue_material)}


def _give_materials(mesh: bpy.types.Mesh, groups: dict[str, np.ndarray]) -> None:
    """One slot per polygon group of the part (teeth, gums or tongue), each polygon in its group's slot;
    the upper and lower teeth share their materials."""
    index = np.zeros(len(mesh.polygons), dtype=np.int32)
    for slot, (group, polygons) in enumerate(groups.items()):
        name, make = PART_MATERIALS[group]
        mesh.materials.append(bpy.data.materials.get(name) or make(name))
        index[polygons] = slot
    mesh.polygons.foreach_set("material_index", index)


def mouth_part_objects(face: bpy.types.Object) -> list[bpy.types.Object]:
    """The face's teeth and tongue objects (children marked as mouth parts)."""
    return [c for c in face.children if MOUTH_PART_PROP in c]


def add_mouth_parts(head: bpy.types.Object, avatar) -> list[bpy.types.Object]:
    """Make the teeth, gums and tongue of the default avatar ``avatar`` and bind them to ``head`` (rigid)."""
    face_mesh = polymesh_from_mesh(head.data)
    from ...emotional_avatar.avatar.mouth import opening_rim

    opening = avatar.head.vertices[opening_rim(avatar.head, avatar.mouth_polygons)]
    parts = mouth_parts(*avatar.mouth_helpers, opening=opening)
    skull, jaw = skull_skin(avatar), jaw_skin(avatar)
    planned = [(key, getattr(parts, key), rigid_binding(face_mesh, getattr(parts, key), skin))
               for key, skin in (("upper", skull), ("lower", jaw), ("tongue", jaw))]   # computed before any write
    made = []
    for key, mesh, binding in planned:
        name = f"{head.name} {PART_NAMES[key]}"
        obj = bpy.data.objects.new(name, mesh_from_polymesh(name, mesh))
        _give_materials(obj.data, mesh.groups)
        obj.parent = head
        obj.matrix_parent_inverse = Matrix.Identity(4)
        obj[BINDING_PROP] = json.dumps(binding.to_dict())
        obj[MOUTH_PART_PROP] = key
        for collection in head.users_collection:
            collection.objects.link(obj)
        made.append(obj)
    return made
