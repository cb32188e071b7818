"""Reading meshes back in Blender tests."""

import bpy
import numpy as np


def evaluated_vertices(obj) -> np.ndarray:
    """(n, 3) float64: ``obj``'s vertices after its shape keys and modifiers, as the depsgraph evaluates them."""
    bpy.context.view_layer.update()
    mesh = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    return co.reshape(-1, 3).astype(np.float64)
