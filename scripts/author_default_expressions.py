"""Regenerate emotional_avatar/animation/default_expressions.json (run with the project's bpy env):

    .venv/blender45/bin/python scripts/author_default_expressions.py

Places the handles on the default avatar by render-detect-raycast (as Avatar Set-up does), plays
each expression's ARKit recipe on its face units and stores the handle motion (see animation/defaults.py).
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main() -> int:
    import importlib

    import bpy

    from emotional_avatar.animation.defaults import DEFAULT_SETS_PATH, author_default_sets
    from emotional_avatar.animation.displacements import save_sets
    from emotional_avatar.avatar import load_default_avatar
    from emotional_avatar.cli.blender_layer import extension_package

    package = extension_package()
    avatar_ops = importlib.import_module(f"{package}.operators.adapters.avatar")
    handle_ops = importlib.import_module(f"{package}.operators.adapters.handles")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    head = avatar_ops.add_default_avatar(bpy.context.scene.collection)
    placement = handle_ops.place_avatar_handles(head)
    sets, details = author_default_sets(load_default_avatar(), placement.vertices)
    save_sets(DEFAULT_SETS_PATH, sets, details, provenance={
        "avatar": "default (MakeHuman head)", "blender": bpy.app.version_string,
        "handle_vertices": placement.vertices.tolist(),
        "how": "render-detect-raycast handles; ARKit recipes in emotional_avatar/animation/recipes.py"})
    print(f"wrote {DEFAULT_SETS_PATH} ({int(placement.missed.sum())} handle rays missed, "
          f"mean snap {placement.snap_error.mean():.4f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
