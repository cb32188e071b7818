"""Run an Emotional Avatar command inside a real Blender, for pipelines and batch jobs:

    blender --background --python scripts/blender_run.py -- demo --out build/demo
    blender --background --python scripts/blender_run.py -- info

Everything after ``--`` goes to ``python -m emotional_avatar``. Blender's own Python must be able to
import scipy, scikit-learn and OpenCV: install the built extension once (it carries their wheels),
or point PYTHONPATH at a site-packages with them. The exit code is the command's.
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _extension_site_packages() -> None:
    """Make the wheels an installed copy of the extension unpacked importable here too."""
    try:
        import bpy
    except ImportError:
        return
    local = Path(bpy.utils.user_resource('EXTENSIONS')) / ".local" / "lib"
    site = local / f"python{sys.version_info[0]}.{sys.version_info[1]}" / "site-packages"
    if site.is_dir() and str(site) not in sys.path:
        sys.path.append(str(site))


def main() -> int:
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    sys.path.insert(0, str(ROOT))
    _extension_site_packages()
    from emotional_avatar.cli import main as cli_main

    return cli_main(argv)


if __name__ == "__main__":
    sys.exit(main())
