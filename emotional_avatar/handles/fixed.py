"""Which vertices Avatar Set-up holds still, chosen from the handles on any head (no Blender).

Far from every handle (geodesic), and the mesh's cuts: a neck, a mask's rim; never its mouth or eye
openings, including a mouth bag cut off deep behind the lips. ``operators/adapters/rig_setup.py`` writes the result to
the "EA Fixed" vertex group, which users may edit.
"""

from __future__ import annotations

import numpy as np

from ..deform.regions import fixed_by_distance, open_cuts
from .refine import EYES, INNER_CORNERS, LOWER_INNER, UPPER_INNER, face_axes, rows

FIXED_RADIUS = 0.5          # vertices farther than this x the face height (geodesic) from every handle stay still:
#                             on the default avatar at 0.9 the back of the head moved 18.5 mm in "EA happy" and the
#                             neck cut 7.6 mm in "EA detail mouth open"; at 0.5 the back moves at most 0.6 mm
#                             (happy) and 2.6 mm (mouth open, the jaw's corner), the cut 0.0 mm, no triangle inverts
OPENING_RADIUS = 0.15       # a boundary loop within this x the face height of the lip or eye handles is an opening
CUT_MARGIN = 0.15           # a cut is held still farther than this x the face height from every handle


def auto_fixed(V: np.ndarray, triangles: np.ndarray, handles: np.ndarray) -> np.ndarray:
    """Sorted vertex indices to hold still on a head whose 100 handles sit on vertices ``handles``."""
    V = np.asarray(V, dtype=np.float64)
    hits = V[handles]
    # forehead to chin: any axis and unit (a Z-up mesh's Y spread of the handles is the face's depth)
    face_height = float(np.linalg.norm(hits[rows([10])[0]] - hits[rows([152])[0]]))
    far = fixed_by_distance(V, triangles, handles, FIXED_RADIUS * face_height)
    cuts = open_cuts(V, triangles, opening_points(hits), OPENING_RADIUS * face_height, handles,
                     CUT_MARGIN * face_height, forward=face_forward(hits))
    return np.union1d(far, cuts)


def opening_points(hits: np.ndarray) -> list[np.ndarray]:
    """The handle points around each opening of the face: the mouth's inner lips, then each eye's lids."""
    mouth = hits[rows((*UPPER_INNER, *LOWER_INNER, *INNER_CORNERS))]
    return [mouth] + [hits[rows([lm for part in eye for lm in part])] for eye in EYES]


def face_forward(hits: np.ndarray) -> np.ndarray:
    """The face's forward axis from its handle points, out of the face (the nose tip in front of the eyes)."""
    lateral, up, _ = face_axes(hits)
    forward = np.cross(lateral, up)
    eyes = hits[rows([33, 133, 263, 362])].mean(axis=0)
    return forward if (hits[rows([1])[0]] - eyes) @ forward >= 0 else -forward
