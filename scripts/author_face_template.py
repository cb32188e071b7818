"""Regenerate emotional_avatar/landmarks/face_template.json (needs the FaceMesh model, no test data):

    EMOTIONAL_AVATAR_DATA=... python scripts/author_face_template.py

The template is FaceMesh v1's own prior face: its 468 points on a plain white 192x192 crop (no face in
it, so the network answers with the shape it has learnt as typical), put in eye-span units (origin
midway between the eye centres, eye line horizontal, x towards the image's right) and made exactly
left-right symmetric.

``mirror[i]`` is the point that point ``i`` becomes in a mirrored face (the 28 midline points map to
themselves). It is the network's own answer: FaceMesh runs on the crops of the sample video set-up
fetches (``data/samples/smile_neutral_640x360.mp4``) and on the same crops flipped left-right; point j of
the flipped run, flipped back, lands on point ``mirror[j]`` of the plain run (optimal assignment on the
mean distances). The prior face alone cannot give it: its mouth corners (61, 76, 191, 42 and their
mirror points) nearly coincide, and a plain assignment there pairs 61 with 306 instead of 291.
The visibility estimator (landmarks/visibility.py) warps faces onto this template; a test checks the
pairing on real frames (tests/core/test_visibility.py).
"""

import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main() -> int:
    from scipy.optimize import linear_sum_assignment
    from scipy.spatial.distance import cdist

    from emotional_avatar.assets.paths import sample_video
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.landmarks import FaceMesh, FaceTracker
    from emotional_avatar.landmarks import indices as ix
    from emotional_avatar.landmarks.facemesh import CROP_SIZE, N_LANDMARKS
    from emotional_avatar.landmarks.tflite import outputs_by_size
    from emotional_avatar.landmarks.roi import roi_from_landmarks
    from emotional_avatar.landmarks.visibility import TEMPLATE_PATH

    mesh = FaceMesh()
    blob = np.ones((1, 3, CROP_SIZE, CROP_SIZE), np.float32)           # white crop, RGB in [0, 1]
    out = outputs_by_size(mesh.net, blob, {"landmarks": N_LANDMARKS * 3, "presence": 1})
    points = out["landmarks"].reshape(N_LANDMARKS, 3)[:, :2].astype(np.float64)

    right = points[[ix.RIGHT_EYE_OUTER, ix.RIGHT_EYE_INNER]].mean(axis=0)
    left = points[[ix.LEFT_EYE_OUTER, ix.LEFT_EYE_INNER]].mean(axis=0)
    d = left - right
    c, s = d / np.linalg.norm(d)
    rot = np.array([[c, s], [-s, c]])
    uv = (points - (right + left) / 2) @ rot.T / np.linalg.norm(d)

    tracker = FaceTracker(mesh=mesh)
    cost = np.zeros((N_LANDMARKS, N_LANDMARKS))
    for frame in VideoSource(sample_video("smile_neutral_640x360.mp4")):
        result = tracker.update(frame.rgb)
        if not result.face_found:
            continue
        crop = mesh.crop(frame.rgb, roi_from_landmarks(result.landmarks))
        runs = []
        for image in (crop, crop[:, ::-1]):
            blob = np.ascontiguousarray(image).astype(np.float32).transpose(2, 0, 1)[None] / 255.0
            runs.append(outputs_by_size(mesh.net, blob, {"landmarks": N_LANDMARKS * 3, "presence": 1})
                        ["landmarks"].reshape(N_LANDMARKS, 3)[:, :2].astype(np.float64))
        plain, flipped = runs
        flipped[:, 0] = CROP_SIZE - flipped[:, 0]
        cost += cdist(flipped, plain)
    _, mirror = linear_sum_assignment(cost)
    if not np.array_equal(mirror[mirror], np.arange(N_LANDMARKS)):
        raise SystemExit("mirror pairing is not an involution")
    mirrored = uv * np.array([-1.0, 1.0])
    symmetric = (uv + mirrored[mirror]) / 2                               # exactly symmetric pairs
    doc = {"format": "emotional_avatar.face_template", "version": 1,
           "how": "FaceMesh v1 output on a white 192x192 crop (its prior face), eye-span units, "
                  "origin between the eye centres, symmetrised; mirror = optimal assignment to mirror images",
           "units": "eye spans (distance between the eye centres); x right, y down",
           "mirror": [int(m) for m in mirror],
           "points": [[round(float(x), 4), round(float(y), 4)] for x, y in symmetric]}
    rows = ",\n".join(f"  [{x}, {y}]" for x, y in doc.pop("points"))
    mirror_row = json.dumps(doc.pop("mirror"))
    head = json.dumps(doc)[:-1]
    TEMPLATE_PATH.write_text(head + f',\n "mirror": {mirror_row},\n "points": [\n' + rows + "\n ]}\n")
    print(f"wrote {TEMPLATE_PATH}: {int(np.sum(mirror == np.arange(N_LANDMARKS)))} midline points, "
          f"asymmetry before symmetrising {np.abs(uv - mirrored[mirror]).mean():.4f} eye spans")
    return 0


if __name__ == "__main__":
    sys.exit(main())
