"""The README's pictures of the real Blender, from the real-Blender test's screenshots.

    .venv/blender45/bin/python scripts/real_blender/readme_images.py [build/real_blender]

Writes docs/real_blender_sidebar.png (the sidebar set up, live, calibrated, baking, side by side)
and docs/real_blender_live.jpg (the whole window in Live View during live mode).
"""

import sys
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parent.parent.parent
SIDEBAR = ("02_avatar", "03_live", "06_calibrated", "07_baking")


def main(shots: Path) -> int:
    images = [cv2.imread(str(shots / f"{name}.png")) for name in SIDEBAR]
    missing = [n for n, im in zip(SIDEBAR, images) if im is None]
    if missing:
        sys.exit(f"error: no screenshots {missing} in {shots}: run tests/real_blender first")
    height = max(im.shape[0] for im in images)
    gap = np.full((height, 12, 3), 255, np.uint8)
    row = []
    for im in images:
        pad = np.full((height - im.shape[0], im.shape[1], 3), 40, np.uint8)
        row += [np.vstack([im, pad]), gap]
    cv2.imwrite(str(ROOT / "docs" / "real_blender_sidebar.png"), np.hstack(row[:-1]))
    window = cv2.imread(str(shots / "03_live_view_solid_window.png"))
    small = cv2.resize(window, (1200, int(window.shape[0] * 1200 / window.shape[1])), interpolation=cv2.INTER_AREA)
    cv2.imwrite(str(ROOT / "docs" / "real_blender_live.jpg"), small, [cv2.IMWRITE_JPEG_QUALITY, 88])
    print("wrote docs/real_blender_sidebar.png, docs/real_blender_live.jpg")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "build" / "real_blender"))
