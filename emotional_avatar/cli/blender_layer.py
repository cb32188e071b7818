"""Reach the Blender layer from the CLI, without the core naming any of its modules.

The Blender layer sits beside the core in the extension package and imports it relatively, as
Blender extensions must. The core asks for the layer's jobs through one entry point: importing the
extension package provides them (``provide_jobs``), and ``blender_jobs()`` hands them to the commands.
Inside Blender that package already exists (``bl_ext.<repo>.<id>``).
From a plain checkout (``python -m emotional_avatar``) the checkout's root is mounted once as the
package ``emotional_avatar_extension`` whose ``emotional_avatar`` submodule *is* the core already
imported, so both layers share one set of modules (and one ``AvatarError``).
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..errors import AvatarError

MOUNT_NAME = "emotional_avatar_extension"
CORE_NAME = __name__.split(".cli.")[0]          # "emotional_avatar" or "bl_ext.<repo>.<id>.emotional_avatar"


@dataclass(frozen=True)
class BlenderJobs:
    """The Blender layer's batch jobs the command line runs (see the extension's ``operators/jobs.py``)."""

    run_bake: Callable        # (video, out, blend, object_name, calibration, settings, frame_start, ...) -> BakeReport
    run_demo: Callable        # (out_dir, engine, samples, resolution, ...) -> {what: path written}
    default_scene: Callable   # (accessories=True) -> the default avatar, set up, in a new scene


_provided: BlenderJobs | None = None


def provide_jobs(jobs: BlenderJobs) -> None:
    """Called by the extension package when it is imported: the jobs ``blender_jobs()`` returns."""
    global _provided
    _provided = jobs


def blender_jobs() -> BlenderJobs:
    """The Blender layer's jobs: the extension package is imported (mounted from a checkout) if need be."""
    require_bpy()
    importlib.import_module(extension_package())
    if _provided is None:
        raise AvatarError("the Blender layer did not provide its jobs: is the extension package complete?")
    return _provided


def require_bpy():
    """Import bpy or explain where the command must run."""
    try:
        import bpy
    except ImportError:
        raise AvatarError("this command needs Blender: run it with the project's environment "
                          "(.venv/blender45/bin/python -m emotional_avatar ...) or inside Blender "
                          "(blender --background --python scripts/blender_run.py -- ...)") from None
    return bpy


def extension_package() -> str:
    """Name of the package that holds ``emotional_avatar``, ``operators`` and ``panels``."""
    parent = CORE_NAME.rpartition(".")[0]
    if parent:
        return parent
    if MOUNT_NAME not in sys.modules:
        root = Path(sys.modules[CORE_NAME].__file__).resolve().parent.parent
        spec = importlib.util.spec_from_file_location(
            MOUNT_NAME, root / "__init__.py", submodule_search_locations=[str(root)])
        package = importlib.util.module_from_spec(spec)
        sys.modules[MOUNT_NAME] = package
        core = sys.modules[CORE_NAME]
        sys.modules[f"{MOUNT_NAME}.emotional_avatar"] = core
        for name, module in list(sys.modules.items()):
            if name.startswith(CORE_NAME + "."):
                sys.modules[MOUNT_NAME + "." + name] = module
        package.emotional_avatar = core
        spec.loader.exec_module(package)
    return MOUNT_NAME


def import_blender_module(name: str):
    """Import a module of the Blender layer by its dotted name inside the extension (for scripts, benchmarks
    and tests; bpy must be importable). The core's own commands use ``blender_jobs()``."""
    require_bpy()
    return importlib.import_module(f"{extension_package()}.{name}")


def register_extension():
    """Register the Blender layer (operators, panels) outside Blender's add-on system; returns the package.

    Unregistered again at interpreter exit: the bpy 4.5 module hangs on exit while Python classes
    are still registered (seen here; 5.x exits cleanly), so scripts and tests must never leave them.
    """
    import atexit

    package = importlib.import_module(extension_package())
    if not getattr(package, "_registered_by_cli", False):
        package.register()
        package._registered_by_cli = True
        atexit.register(unregister_extension)
    return package


def unregister_extension() -> None:
    """Undo ``register_extension`` (safe to call twice)."""
    package = sys.modules.get(extension_package())
    if package is not None and getattr(package, "_registered_by_cli", False):
        package.unregister()
        package._registered_by_cli = False
