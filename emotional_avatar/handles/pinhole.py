"""A pinhole camera: pixels to rays and points to pixels, in any frame the caller chooses."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PinholeCamera:
    """Camera looking down its local -Z with +Y up (Blender's and OpenGL's convention).

    camera_to_frame : (4, 4) pose of the camera in the frame rays are wanted in (e.g. a mesh's local
                      frame; it may include that frame's scale).
    focal_px        : focal length in pixels (square pixels).
    width, height   : image size in pixels; the principal point is the image centre.
    """

    camera_to_frame: np.ndarray
    focal_px: float
    width: int
    height: int

    def rays(self, pixels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Ray origins and unit directions through pixel positions (x right, y down, pixel centres at .5)."""
        pixels = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
        local = np.stack([(pixels[:, 0] - self.width / 2) / self.focal_px,
                          -(pixels[:, 1] - self.height / 2) / self.focal_px,
                          -np.ones(len(pixels))], axis=1)
        pose = np.asarray(self.camera_to_frame, dtype=np.float64)
        directions = local @ pose[:3, :3].T
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        origins = np.broadcast_to(pose[:3, 3], directions.shape).copy()
        return origins, directions

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel positions of points given in the same frame (points behind the camera give NaN)."""
        frame_to_camera = np.linalg.inv(np.asarray(self.camera_to_frame, dtype=np.float64))
        local = np.asarray(points, dtype=np.float64) @ frame_to_camera[:3, :3].T + frame_to_camera[:3, 3]
        depth = -local[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            x = self.width / 2 + self.focal_px * local[:, 0] / depth
            y = self.height / 2 - self.focal_px * local[:, 1] / depth
        out = np.stack([x, y], axis=1)
        out[depth <= 0] = np.nan
        return out
