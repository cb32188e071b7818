"""The rotated square region FaceMesh looks at, and the affine maps between image and crop."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import indices as ix

#: MediaPipe enlarges the face box by 1.5 so the whole face, chin and brows included, is in the crop
ROI_SCALE = 1.5


@dataclass(frozen=True)
class Roi:
    """A square in image pixels: centre (2,), side length, rotation (radians, counter-clockwise in the image)."""

    center: np.ndarray
    size: float
    angle: float

    def shifted(self, up: float) -> "Roi":
        """The same square moved by ``up`` times its side towards the forehead (negative: the chin)."""
        c, s = np.cos(self.angle), np.sin(self.angle)
        face_down = np.array([-s, c])                     # the upright crop's +y axis, in image pixels
        return Roi(self.center - up * self.size * face_down, self.size, self.angle)

    def image_to_crop(self, crop_size: int) -> np.ndarray:
        """2x3 affine taking image pixels to crop pixels (crop upright: the eye line horizontal)."""
        c, s = np.cos(self.angle), np.sin(self.angle)
        k = crop_size / self.size
        rot = k * np.array([[c, s], [-s, c]])      # rotate by -angle: eye line horizontal
        shift = np.array([crop_size / 2, crop_size / 2]) - rot @ self.center
        return np.hstack([rot, shift[:, None]])

    def crop_to_image(self, points: np.ndarray, crop_size: int) -> np.ndarray:
        """Map crop points (n, 3) (x, y, z in crop pixels) to image pixels; z is scaled like x and y."""
        m = self.image_to_crop(crop_size)
        # m[:, :2] is k * rotation, so its inverse is the transpose / k^2; np.linalg.inv is avoided because
        # the OpenBLAS in Blender 4.5's numpy (0.3.23) wakes its worker threads even for a 2x2 inverse
        inv = m[:, :2].T * (self.size / crop_size) ** 2
        xy = (points[:, :2] - m[:, 2]) @ inv.T
        z = points[:, 2:3] * (self.size / crop_size)
        return np.hstack([xy, z])


def _eye_angle(right_eye: np.ndarray, left_eye: np.ndarray) -> float:
    """Rotation that makes the line from the right eye to the left eye horizontal (image y points down)."""
    d = left_eye - right_eye
    return float(np.arctan2(d[1], d[0]))


def roi_from_detection(box: np.ndarray, keypoints: np.ndarray) -> Roi:
    """Crop from a BlazeFace box (4,) and keypoints (6, 2), rotated by the eye line (MediaPipe's rule)."""
    center = np.array([(box[0] + box[2]) / 2, (box[1] + box[3]) / 2])
    size = max(box[2] - box[0], box[3] - box[1]) * ROI_SCALE
    return Roi(center, float(size), _eye_angle(keypoints[0], keypoints[1]))


def roi_from_landmarks(landmarks: np.ndarray) -> Roi:
    """Crop for the next frame from this frame's landmarks (468, 3): box of the points in the rotated frame."""
    angle = _eye_angle(landmarks[ix.RIGHT_EYE_OUTER, :2], landmarks[ix.LEFT_EYE_OUTER, :2])
    c, s = np.cos(angle), np.sin(angle)
    rot = np.array([[c, s], [-s, c]])                      # image -> upright face frame
    upright = landmarks[:, :2] @ rot.T
    lo, hi = upright.min(axis=0), upright.max(axis=0)
    center = ((lo + hi) / 2) @ rot                         # back to image coordinates
    size = float(max(hi - lo)) * ROI_SCALE
    return Roi(center, size, angle)
