"""Emotional Avatar: a Blender extension that mirrors a webcam user's expression on a 3D avatar.

This file only registers; the work lives in three sub-packages:

- ``emotional_avatar/``     the core: numpy/scipy/scikit-learn/OpenCV, never ``bpy``; testable alone.
- ``operators/adapters/``   the lower floor of the Blender layer: reads and writes Blender data.
- ``operators/``            the upper floor: thin ``bpy`` operators, one per action or job, calling the core and
                            the adapters.
- ``panels/``               sidebar UI (View3D > Sidebar > Avatar): drawing only.

The core never imports the layer above it: the command line's jobs that need Blender (bake, demo) reach it
through ``emotional_avatar.cli.blender_layer.blender_jobs()``, which this package provides when imported.
"""

try:
    import numpy  # noqa: F401  Blender's own builds bundle it; the extension's wheels never carry it
except ImportError:
    raise ImportError("Emotional Avatar needs numpy, which blender.org's builds include. This Blender has none "
                      "(Debian's and Ubuntu's blender package leave it out): install python3-numpy, e.g. "
                      "'sudo apt install python3-numpy', then enable the extension again") from None

from . import operators, panels, properties  # noqa: E402
from .emotional_avatar.cli.blender_layer import BlenderJobs, provide_jobs  # noqa: E402
from .operators import demo, jobs  # noqa: E402

# on import, not in register(): the command line imports this package without registering its classes
provide_jobs(BlenderJobs(run_bake=jobs.run_bake, run_demo=demo.run_demo, default_scene=jobs.default_scene))


def register():
    properties.register()
    operators.register()
    panels.register()


def unregister():
    panels.unregister()
    operators.unregister()
    properties.unregister()
