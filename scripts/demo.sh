#!/usr/bin/env bash
# The main job on a fresh machine: set up, then build and render the default avatar.
#   bash scripts/demo.sh [demo options]     -> build/demo/avatar.blend, build/demo/avatar.png
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
bash scripts/setup.sh blender45
exec .venv/blender45/bin/python -m emotional_avatar demo "$@"
