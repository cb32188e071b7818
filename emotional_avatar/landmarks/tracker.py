"""MediaPipe-style face tracking: detect once, then follow the face with the previous frame's landmarks."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .detector import Detection, FaceDetector
from .facemesh import FaceMesh
from .roi import roi_from_detection, roi_from_landmarks


@dataclass(frozen=True)
class TrackResult:
    """What the tracker saw in one frame.

    face_found : whether landmarks are valid in this frame.
    landmarks : (468, 3) float64 image pixels (z in the same scale), or None without a face.
    presence : FaceMesh's face-presence score of the returned landmarks (0 without a face).
    detected : whether the detector ran in this frame (False while tracking).
    n_faces : faces the detector saw when it ran (0 when it did not run).
    """

    face_found: bool
    landmarks: np.ndarray | None
    presence: float
    detected: bool
    n_faces: int


#: detections checked with FaceMesh before a frame is declared faceless
MAX_CANDIDATES = 3
#: a detection is "confident" when it scores at least this share of the best detection in the frame
CONFIDENT_SHARE = 0.75
#: smallest tile side (pixels) of the fallback search for small faces in still images
TILE_MIN = 192
#: passes of "crop from the landmarks, run FaceMesh again" after a detection (the crop converges in ~2)
REFINE_PASSES = 2
#: FaceMesh's points depend on where the face sits in its crop: moving the crop by 3% of its side shifts
#: the features by 0.002-0.01 eye spans, as much as a subtle expression. So every crop taken from landmarks
#: is run twice, moved this far towards the forehead and towards the chin, and the two answers averaged.
#: On the avatar's per-session renders this lifts per-user accuracy from 0.93 to 0.96 (bench/NOTES.md);
#: it costs one more FaceMesh pass (~2.5 ms) a frame. ``crop_shifts=(0.0,)`` is the single-crop tracker.
#: 6 of the crop's 192 pixels (3.1%; 3% until calibration schema 4): the two crops are then rows of one
#: warp (``FaceMesh.shifted_crops``).
CROP_SHIFTS = (6 / 192, -6 / 192)
#: one crop as the landmarks give it: ~3 ms a frame faster, a little shakier
ONE_CROP = (0.0,)


class FaceTracker:
    """Follows one face through a sequence of RGB frames.

    The detector only runs when there is no track (start, or presence fell below
    ``presence_threshold``). At start the largest face is chosen; on re-detection the face
    nearest the last known position, so with several faces the same person stays followed.
    """

    def __init__(self, detector: FaceDetector | None = None, mesh: FaceMesh | None = None,
                 presence_threshold: float = 0.5, crop_shifts: tuple[float, ...] = CROP_SHIFTS):
        if not crop_shifts:
            raise ValueError("crop_shifts needs at least one shift (0.0: one crop as given)")
        self.detector = detector or FaceDetector()
        self.mesh = mesh or FaceMesh()
        self.presence_threshold = presence_threshold
        self.crop_shifts = tuple(float(s) for s in crop_shifts)
        self._previous: np.ndarray | None = None     # landmarks of the last tracked frame
        self._last_center: np.ndarray | None = None  # where the followed face was last seen

    def reset(self) -> None:
        """Forget the followed face (the next frame picks the largest face again)."""
        self._previous = None
        self._last_center = None

    def _run_from_landmarks(self, rgb: np.ndarray, landmarks: np.ndarray) -> tuple[np.ndarray, float]:
        """FaceMesh on the crop these landmarks define, once per crop shift: (mean landmarks, lowest presence)."""
        roi = roi_from_landmarks(landmarks)
        crops = self.mesh.shifted_crops(rgb, roi, self.crop_shifts)
        runs = [self.mesh.run(rgb, roi.shifted(up), crop) for up, crop in zip(self.crop_shifts, crops)]
        if len(runs) == 1:
            return runs[0]
        return np.mean([points for points, _ in runs], axis=0), min(presence for _, presence in runs)

    def _candidates(self, detections: list[Detection]) -> list[Detection]:
        """Detections in the order to try: largest first at start, nearest the last position later."""
        if not detections:
            return []
        if self._last_center is None:
            # largest first among the confident ones: a weak, large false box (a patch of clothing that
            # BlazeFace scores ~0.5-0.7 next to a real face at 0.95) goes after every confident face
            best = max(d.score for d in detections)
            return sorted(detections, key=lambda d: (d.score < CONFIDENT_SHARE * best, -d.area))
        return sorted(detections, key=lambda d: float(np.linalg.norm(d.center - self._last_center)))

    def _from_detection(self, rgb: np.ndarray, tiled: bool = False) -> TrackResult:
        detections = self.detector.detect(rgb)
        if not detections and tiled:
            # the short-range model misses faces below ~1/10 of the image side (group photos): look in tiles
            detections = self.detector.detect_tiled(rgb, max(TILE_MIN, min(rgb.shape[:2]) // 2))
        best_presence = 0.0
        # FaceMesh's presence score confirms a candidate: a false detection (a patch of background that
        # BlazeFace scores 0.6-0.7) must not win just for being the largest box
        for face in self._candidates(detections)[:MAX_CANDIDATES]:
            landmarks, presence = self.mesh.run(rgb, roi_from_detection(face.box, face.keypoints))
            if presence >= self.presence_threshold:
                # one more pass on the crop the landmarks define: the box from BlazeFace frames the face a
                # little differently from the tracking crop, and that shifts the points systematically;
                # refined, stills and tracked frames give the same landmarks for the same face
                for _ in range(REFINE_PASSES):
                    refined, refined_presence = self._run_from_landmarks(rgb, landmarks)
                    if refined_presence < self.presence_threshold:
                        break
                    landmarks, presence = refined, refined_presence
                return self._keep(TrackResult(True, landmarks, presence, True, len(detections)))
            best_presence = max(best_presence, presence)
        return TrackResult(False, None, best_presence, True, len(detections))

    def _keep(self, result: TrackResult) -> TrackResult:
        self._previous = result.landmarks
        self._last_center = result.landmarks[:, :2].mean(axis=0)
        return result

    def update(self, rgb: np.ndarray) -> TrackResult:
        """Landmarks for the next frame (RGB uint8, h x w x 3)."""
        if self._previous is not None:
            landmarks, presence = self._run_from_landmarks(rgb, self._previous)
            if presence >= self.presence_threshold:
                return self._keep(TrackResult(True, landmarks, presence, False, 0))
            self._previous = None          # lost: fall through to a fresh detection in this frame
        return self._from_detection(rgb)

    def process_image(self, rgb: np.ndarray) -> TrackResult:
        """One still image: detect afresh (the largest face), without touching the track.

        When the whole-image pass finds nothing, small faces are searched in tiles (slower; stills only).
        """
        previous, center = self._previous, self._last_center
        self.reset()
        try:
            return self._from_detection(rgb, tiled=True)
        finally:
            self._previous, self._last_center = previous, center
