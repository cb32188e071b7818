"""Regenerate emotional_avatar/templates/canonical_face.json (plain Python, needs the default avatar data):

    EMOTIONAL_AVATAR_DATA=... python scripts/author_canonical_face.py

The built-in templates are drawn on a frontal orthographic view of the default avatar's face: each of
the 100 handle landmarks gets its pixel position on a 1024x1024 canvas (x right, y down, the face's own
left on the image's right as in a photo of it).
"""

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main() -> int:
    from emotional_avatar.avatar import load_default_avatar
    from emotional_avatar.handles.layout import HANDLE_LANDMARKS
    from emotional_avatar.templates.canonical import CANONICAL_PATH, CANVAS

    provenance = json.loads((ROOT / "emotional_avatar/animation/default_expressions.json").read_text())["provenance"]
    vertices = load_default_avatar().head.vertices[np.array(provenance["handle_vertices"])]
    xy = np.stack([vertices[:, 0], -vertices[:, 1]], axis=1)         # front view: +x right, +y up
    centre = (xy.min(0) + xy.max(0)) / 2
    scale = 0.78 * CANVAS / np.ptp(xy, axis=0).max()
    px = (xy - centre) * scale + CANVAS / 2
    doc = {"format": "emotional_avatar.canonical_face", "version": 1, "canvas": CANVAS,
           "how": "frontal orthographic view of the default avatar's handle vertices",
           "points": {str(int(lm)): [round(float(x), 2), round(float(y), 2)]
                      for lm, (x, y) in zip(HANDLE_LANDMARKS, px)}}
    rows = [f'  "{k}": {v}' for k, v in doc.pop("points").items()]
    head = json.dumps(doc)[:-1]
    CANONICAL_PATH.write_text(head + ',\n "points": {\n' + ",\n".join(rows) + "\n }}\n")
    print(f"wrote {CANONICAL_PATH}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
