"""Face landmarks: BlazeFace detection, FaceMesh 468-point landmarks, tracking, smoothing, head pose.

- ``detector.py``  BlazeFace short range (128x128, 896 anchors) -> face boxes and 6 keypoints.
- ``facemesh.py``  FaceMesh v1 on a rotated 192x192 crop -> 468x3 landmarks and a presence score.
- ``roi.py``       the rotated square crop (from a detection or from the previous landmarks).
- ``tracker.py``   MediaPipe-style tracking: landmarks of frame t give the crop of frame t+1.
- ``smoothing.py`` One Euro filter for landmarks (switchable).
- ``pose.py``      similarity (Umeyama) alignment to a neutral on rigid points; head rotation.
- ``visibility.py`` per-frame face-visibility confidence (a hand over the mouth) from the mirror symmetry
                   of the face's shape-free texture; ``face_template.json`` is its symmetric template.
- ``iris.py``      MediaPipe Iris on the two eye crops -> 71 eye-contour and 5 iris points per eye.
- ``eyes.py``      openness and gaze (eyeball model) per eye; blink and gaze relative to the user's neutral;
                   ``EyeTracker`` runs the iris network where the lids may have moved.
- ``indices.py``   named FaceMesh landmark indices used across the package.
"""

from .detector import Detection, FaceDetector
from .facemesh import FaceMesh
from .tracker import FaceTracker, TrackResult
from .visibility import LOW_VISIBILITY, Visibility, VisibilityEstimator

__all__ = ["Detection", "FaceDetector", "FaceMesh", "FaceTracker", "LOW_VISIBILITY", "TrackResult", "Visibility",
           "VisibilityEstimator"]
