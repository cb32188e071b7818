"""The handle layout: 100 FaceMesh v1 landmarks in the spirit of Candide-3's ~100 vertices
(the paper uses 97). Contours of brows, eyes, lips and the face oval, the nose, and the cheeks:
the points whose motion defines an expression. "right" is the subject's right.
"""

import numpy as np

HANDLE_PARTS: dict[str, tuple[int, ...]] = {
    "right_brow": (46, 53, 52, 65, 55, 70, 63, 105, 66, 107),
    "left_brow": (276, 283, 282, 295, 285, 300, 293, 334, 296, 336),
    "right_eye": (33, 160, 159, 158, 133, 153, 145, 144),
    "left_eye": (263, 387, 386, 385, 362, 380, 374, 373),
    "nose": (168, 6, 195, 4, 1, 2, 98, 327),
    "outer_lips": (61, 185, 40, 39, 37, 0, 267, 269, 270, 409, 291, 375, 321, 405, 314, 17, 84, 181, 91, 146),
    "inner_lips": (78, 81, 13, 311, 308, 402, 14, 178, 82, 312, 87, 317),
    "cheeks": (50, 280, 117, 346, 205, 425),
    "face_oval": (10, 297, 284, 389, 454, 361, 397, 379, 400, 152, 176, 150, 172, 132, 234, 162, 54, 67),
}

#: all handle landmarks, in a fixed order (handle k is FaceMesh landmark HANDLE_LANDMARKS[k])
HANDLE_LANDMARKS: np.ndarray = np.array([i for part in HANDLE_PARTS.values() for i in part], dtype=np.int64)

assert len(set(HANDLE_LANDMARKS.tolist())) == len(HANDLE_LANDMARKS) == 100, "handle layout must be 100 unique points"


def part_of_handle() -> np.ndarray:
    """Name of the face part of each handle, in HANDLE_LANDMARKS order."""
    return np.array([name for name, part in HANDLE_PARTS.items() for _ in part])
