"""Blender operators, the upper floor of the Blender layer: one module per user action or job, each thin,
reading its inputs, calling the core and the adapters (``adapters/``, the lower floor, which reads and
writes Blender data and never imports an operator), and reporting.

The modal jobs (live mode, calibration, a modal bake) share one lifecycle (modal.py) and one registry of
running jobs (running.py). Heavy work (and the core's OpenCV and scikit-learn imports) happens inside
``execute``; registering stays light. ``jobs.py`` and ``demo.py`` are the command line's batch jobs.
"""

import bpy

from . import (accessories, bake, calibrate, default_avatar, handle_markers, live, live_view, setup,
               templates)
from .adapters import caches

classes = (*default_avatar.classes, *accessories.classes, *setup.classes, *handle_markers.classes,
           *bake.classes, *live.classes, *live_view.classes, *calibrate.classes, *templates.classes)
MODULES = (caches, live, calibrate, bake)    # their register()/unregister() add and remove handlers


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    for module in MODULES:
        module.register()


def unregister():
    for module in reversed(MODULES):
        module.unregister()              # stops a running session or bake first: threads, timer, camera
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
