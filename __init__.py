"""Emotional Avatar: a Blender extension that mirrors a webcam user's expression on a 3D avatar.

This file only registers; the work lives in three sub-packages:

- ``emotional_avatar/``  the core: numpy/scipy/scikit-learn/OpenCV, never ``bpy``; testable alone.
- ``operators/``         thin ``bpy`` operators (and their bpy helpers) that call the core.
- ``panels/``            sidebar UI (View3D > Sidebar > Avatar): drawing only.
"""

try:
    import numpy  # noqa: F401  Blender's own builds bundle it; the extension's wheels never carry it
except ImportError:
    raise ImportError("Emotional Avatar needs numpy, which blender.org's builds include. This Blender has none "
                      "(Debian's and Ubuntu's blender package leave it out): install python3-numpy, e.g. "
                      "'sudo apt install python3-numpy', then enable the extension again") from None

from . import operators, panels, properties  # noqa: E402


def register():
    properties.register()
    operators.register()
    panels.register()


def unregister():
    panels.unregister()
    operators.unregister()
    properties.unregister()
