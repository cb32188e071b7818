"""The head turn that bends the neck: an empty at the neck pivot, hooked by the face and its parts.

Mechanism: a Hook modifier on the face (and on each mesh child: accessories, eyes) to one empty,
"EA Head Turn", a child of the face at the rig's pivot. A hook blends linearly, ``v' = v + w (H v - v)``
with the vertex group's weight ``w`` and no normalisation, so one editable group ("EA Head Turn": 1 on
the head, smoothstep to 0 at the neck cut) says everything, and the modifier sits after the shape keys
(expressions first, then the turn). An armature would need a second, fixed neck bone with complementary
weights (Blender normalises armature weights: a head bone alone turns a weight-0.3 vertex fully) and the
same linear blend; a single empty is simpler to set up, to drive and to key.

Live mode and Bake Video write the turn as the empty's ``rotation_quaternion`` (local to the face: the
head quaternion in the avatar's frame, about the pivot); the face object stays where it is. A face set up
before this (no empty) still turns as an object (operators/adapters/live_avatar.py); the next Avatar Set-up gives it
the empty. Accessories added after set-up get their hook when live mode or a bake starts
(``ensure_hooks``).
"""

from __future__ import annotations

import numpy as np
import bpy
from mathutils import Matrix, Vector

from ...emotional_avatar.animation.neck import follower_weights, neck_weights, rigid_weight
from ...emotional_avatar.avatar.default import boundary_vertices
from .accessory_binding import BINDING_PROP, follower_for
from .handle_markers import MARKER_PROP

CONTROL_PROP = "emotional_avatar_head_turn"      # marks the face's control empty
CONTROL_NAME = GROUP = MODIFIER = "EA Head Turn"


def control_of(face: bpy.types.Object) -> bpy.types.Object | None:
    """The face's head-turn empty, or None (a face set up before it existed turns as an object)."""
    return next((c for c in face.children if c.type == 'EMPTY' and CONTROL_PROP in c), None)


def group_weights(obj: bpy.types.Object, name: str = GROUP) -> np.ndarray | None:
    """Weights (n,) of ``obj``'s vertex group ``name`` (0 where a vertex is not in it), or None."""
    group = obj.vertex_groups.get(name)
    if group is None:
        return None
    index, weights = group.index, np.zeros(len(obj.data.vertices))
    for vertex in obj.data.vertices:
        for g in vertex.groups:
            if g.group == index:
                weights[vertex.index] = g.weight
    return weights


def _face_weights(face: bpy.types.Object, rig, mesh) -> tuple[np.ndarray, bool]:
    """(weights, computed): the user's group when the face has one (kept as edited), else computed."""
    kept = group_weights(face)
    if kept is not None:
        return kept, False
    return neck_weights(mesh.vertices, rig.pivot, rig.handle_positions(mesh), boundary_vertices(mesh)), True


def _child_weights(child: bpy.types.Object, face_weights: np.ndarray):
    """A mesh child's weights: an accessory's from the skin it is bound to, anything else turns whole (1)."""
    n = len(child.data.vertices)
    if BINDING_PROP not in child:
        return np.ones(n)
    follower = follower_for(child)
    if follower.binding.n_face_vertices != len(face_weights):
        return np.ones(n)                       # bound to another mesh (set-up will say so): turn whole
    if getattr(follower, "motion", "deform") == "rigid":
        return np.full(n, rigid_weight(face_weights, follower.selection))
    return follower_weights(face_weights, follower.selection, follower.basis.apply)


def _write_group(obj: bpy.types.Object, weights: np.ndarray) -> None:
    """Replace ``obj``'s "EA Head Turn" group by ``weights`` (vertices at 0 left out of it)."""
    group = obj.vertex_groups.get(GROUP) or obj.vertex_groups.new(name=GROUP)
    group.remove(list(range(len(obj.data.vertices))))
    whole = np.flatnonzero(weights >= 1.0)
    group.add(whole.tolist(), 1.0, 'REPLACE')
    for i in np.flatnonzero((weights > 0.0) & (weights < 1.0)):
        group.add([int(i)], float(weights[i]), 'REPLACE')


def _ensure_control(face: bpy.types.Object, pivot) -> bpy.types.Object:
    """The empty at the pivot (face-local), created and linked beside the face if it is missing."""
    control = control_of(face)
    if control is None:
        control = bpy.data.objects.new(CONTROL_NAME, None)
        control.empty_display_type = 'SPHERE'
        control[CONTROL_PROP] = 1
        control.parent = face
        for collection in face.users_collection:
            collection.objects.link(control)
    control.matrix_parent_inverse = Matrix.Identity(4)
    control.rotation_mode = 'QUATERNION'
    control.location = Vector(pivot)
    control.rotation_quaternion = (1.0, 0.0, 0.0, 0.0)
    size = max(face.dimensions) / max(max(face.scale), 1e-12)
    control.empty_display_size = 0.15 * size
    return control


def _hook(obj: bpy.types.Object, face: bpy.types.Object, control: bpy.types.Object) -> None:
    """Give ``obj`` (the face or its child) the Hook modifier to ``control``, first in its stack, at rest."""
    mod = obj.modifiers.get(MODIFIER)
    if mod is None or mod.type != 'HOOK':
        mod = obj.modifiers.new(MODIFIER, 'HOOK')
    mod.object, mod.vertex_group = control, GROUP
    mod.falloff_type, mod.strength = 'NONE', 1.0
    # the hook maps v -> obj^-1 control parentinv v; at rest (the control at the pivot, unturned) that is identity
    local = Matrix.Identity(4) if obj is face else obj.matrix_parent_inverse @ obj.matrix_basis
    mod.matrix_inverse = (local.inverted() @ Matrix.Translation(control.location)).inverted()
    index = obj.modifiers.find(MODIFIER)
    if index > 0:
        obj.modifiers.move(index, 0)


def _hooked_children(face: bpy.types.Object) -> list[bpy.types.Object]:
    """The face's mesh children that turn with it (accessories, eyes, the user's props; not handle markers)."""
    return [c for c in face.children if c.type == 'MESH' and MARKER_PROP not in c]


def write_head_turn(face: bpy.types.Object, rig, mesh) -> None:
    """Set-up's part: the empty, the face's group (computed unless the user has one) and every hook.

    The children's groups are derived from the face's and rewritten each time. All weights are computed
    before anything is written.
    """
    weights, computed = _face_weights(face, rig, mesh)
    children = {child: _child_weights(child, weights) for child in _hooked_children(face)}
    control = _ensure_control(face, rig.pivot)
    if computed:
        _write_group(face, weights)
    _hook(face, face, control)
    for child, child_weights in children.items():
        _write_group(child, child_weights)
        _hook(child, face, control)


def ensure_hooks(face: bpy.types.Object) -> bpy.types.Object | None:
    """The face's control, its mesh children hooked to it (an accessory added after set-up gets its
    hook here); None for a face without a control."""
    control = control_of(face)
    if control is None:
        return None
    missing = [c for c in _hooked_children(face) if c.modifiers.get(MODIFIER) is None]
    if missing:
        weights = group_weights(face)
        weights = np.ones(len(face.data.vertices)) if weights is None else weights
        planned = {child: _child_weights(child, weights) for child in missing}
        for child, child_weights in planned.items():
            _write_group(child, child_weights)
            _hook(child, face, control)
    return control
