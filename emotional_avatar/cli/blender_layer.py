"""Reach the Blender layer (``operators/``) from the CLI.

The Blender layer sits beside the core in the extension package and imports it relatively, as
Blender extensions must. Inside Blender that package already exists (``bl_ext.<repo>.<id>``).
From a plain checkout (``python -m emotional_avatar``) the checkout's root is mounted once as the
package ``emotional_avatar_extension`` whose ``emotional_avatar`` submodule *is* the core already
imported, so both layers share one set of modules (and one ``AvatarError``).
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path

from ..errors import AvatarError

MOUNT_NAME = "emotional_avatar_extension"
CORE_NAME = __name__.split(".cli.")[0]          # "emotional_avatar" or "bl_ext.<repo>.<id>.emotional_avatar"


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
    """Import ``operators.<name>``-style modules of the Blender layer (bpy must be importable)."""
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
