"""Emotional Avatar: a Blender extension that mirrors a webcam user's expression on a 3D avatar.

This file only registers; the work lives in three sub-packages:

- ``emotional_avatar/``  the core: numpy/scipy/scikit-learn/OpenCV, never ``bpy``; testable alone.
- ``operators/``         thin ``bpy`` operators (and their bpy helpers) that call the core.
- ``panels/``            sidebar UI (View3D > Sidebar > Avatar): drawing only.
"""

from . import operators, panels, properties


def register():
    properties.register()
    operators.register()
    panels.register()


def unregister():
    panels.unregister()
    operators.unregister()
    properties.unregister()
