"""Per-frame analysis: landmarks -> head pose -> features (+ the expression network) -> probabilities -> label.

Everything heavy is set up in the constructor; ``analyze(frame)`` is array work only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..landmarks.eyes import EyeNeutral, EyeState, EyeTracker, RunningEyeNeutral, eye_state, make_eye_neutral
from ..landmarks.pose import head_rotation, to_euler_degrees, to_quaternion
from ..landmarks.smoothing import OneEuroFilter
from ..landmarks.tracker import CROP_SHIFTS, FaceTracker
from ..landmarks.visibility import LOW_VISIBILITY, VisibilityEstimator
from ..appearance.model import AppearanceModel, NetworkClassifier
from . import CLASSES
from .features import Neutral, features, make_neutral
from .temporal import ExpressionFilter


@dataclass(frozen=True)
class FrameAnalysis:
    """One frame's result. Arrays are None when no face was found.

    landmarks (468, 3) image pixels; features (n_features,); appearance (7,) the expression network's
    probabilities (``appearance.NET_LABELS`` order; None when the analyzer runs without the network);
    head_quaternion (4,) w, x, y, z and head_euler (3,) degrees (pitch, yaw, roll) relative to the
    neutral; probabilities (5,) raw per frame; filtered (5,) after the temporal filter; label: the
    filtered label (None before any face); visibility: how surely the face is really seen, in [0, 1]
    (``landmarks.visibility``; low with a hand over the mouth, when the landmarks there are guesses; None
    when the analyzer runs without the estimator). A frame seen only in part moves the filtered
    probabilities that much less, so the label holds through an occlusion; the raw output stays.
    eyes: blink and gaze relative to the user's neutral (``landmarks.eyes.EyeState``); None without a face,
    before the eyes' neutral is known, or when the analyzer runs without eye tracking.
    """

    time: float
    index: int
    face_found: bool
    landmarks: np.ndarray | None
    features: np.ndarray | None
    head_quaternion: np.ndarray | None
    head_euler: np.ndarray | None
    probabilities: np.ndarray | None
    raw_label: str | None
    filtered: np.ndarray
    label: str | None
    appearance: np.ndarray | None = None
    visibility: float | None = None
    adapted: int | None = None
    eyes: EyeState | None = None

    @property
    def low_confidence(self) -> bool:
        """True when the face is not really seen: no face, or the visibility below ``LOW_VISIBILITY``."""
        return not self.face_found or (self.visibility is not None and self.visibility < LOW_VISIBILITY)


class ExpressionAnalyzer:
    """Tracks one face and recognises its expression frame by frame.

    Parameters
    ----------
    tracker : None = a ``FaceTracker`` with the classifier's ``crop_shifts`` (a calibration says how its
        frames were tracked), else with ``crop_shifts`` (None: the default two crops).
    classifier : a ``UserClassifier`` (carries its neutral), a ``PrototypeClassifier`` (FACS rules on the
        geometry alone), or None for the person-independent ``NetworkClassifier``.
    neutral : the neutral reference for the geometric features; None = the first ``neutral_frames`` faces.
    smoothing : One Euro filter for the landmarks, or None to switch it off.
    appearance : the expression network on the face crop; None = loaded when the classifier needs it.
    visibility : the face-visibility estimator (0.4 ms a frame); None = a new one, False = none.
    stills : True for photos (``ImageFolderSource.stills``): every image is analyzed on its own, with a
        fresh detection, no landmark smoothing, no temporal filter (the label is the image's own) and a
        visibility with no memory; False (default) for videos and cameras, which keep all three.
        Why: photos of different moments or people are not a sequence; filtering them as one let the
        label of one photo leak into the next (issue 19: balanced 0.30 filtered against 0.51 raw).
    adapt_neutral : videos and cameras: re-estimate the neutral slowly from frames the classifier calls
        neutral (``neutral_adaptation.NeutralAdaptation``), for a calibration used in another session.
    network_every : videos and cameras: run the expression network on one frame in this many and reuse
        its reading in between (1, the default: every frame). The network is about a third of a tracked
        frame's cost; an expression outlasts a frame, and the label is filtered over several anyway. Stills
        always run it. A frame after a lost face runs it afresh.
    eyes : eye tracking (blink, gaze: ``landmarks.eyes.EyeTracker``); None = a new one, False = none.
    eye_neutral : the user's eyes looking at the screen; None = learnt as the run goes
        (``landmarks.eyes.RunningEyeNeutral``; photos: the first one), also with a calibration's neutral: the
        eyes' neutral is not part of a calibration.
    """

    def __init__(self, tracker: FaceTracker | None = None, classifier=None, neutral: Neutral | None = None,
                 smoothing: OneEuroFilter | None = None, temporal: ExpressionFilter | None = None,
                 neutral_frames: int = 1, appearance: AppearanceModel | None = None,
                 visibility: VisibilityEstimator | None | bool = None,
                 crop_shifts: tuple[float, ...] | None = None, stills: bool = False, adapt_neutral: bool = False,
                 network_every: int = 1, eyes: EyeTracker | None | bool = None,
                 eye_neutral: EyeNeutral | None = None):
        crop_shifts = getattr(classifier, "crop_shifts", None) or crop_shifts or CROP_SHIFTS
        self.tracker = tracker or FaceTracker(crop_shifts=crop_shifts)
        self.classifier = classifier if classifier is not None else NetworkClassifier()
        if appearance is None and getattr(self.classifier, "uses_appearance", False):
            appearance = AppearanceModel()
        self.appearance = appearance
        self.neutral = getattr(classifier, "neutral", None) or neutral
        self.smoothing = smoothing
        self.temporal = temporal or ExpressionFilter(len(CLASSES))
        self.neutral_frames = neutral_frames
        self.visibility = VisibilityEstimator() if visibility is None else (visibility or None)
        self.stills = bool(stills)
        self.adapt_neutral = bool(adapt_neutral) and not self.stills
        self.adaptation = None           # made when the neutral is known
        if int(network_every) != network_every or network_every < 1:
            raise ValueError(f"network_every must be a whole number of frames >= 1, got {network_every}")
        self.network_every = int(network_every)
        self._reading: np.ndarray | None = None      # the last network reading and how many frames it has served
        self._reading_age = 0
        self._neutral_samples: list[np.ndarray] = []
        self.eyes = EyeTracker() if eyes is None or eyes is True else (eyes or None)
        self.eye_neutral = eye_neutral
        self._running_eyes = RunningEyeNeutral()          # the eyes' neutral when none is given

    @property
    def mode(self) -> str:
        """'stills' (each image on its own) or 'sequence' (tracked, smoothed if asked, filtered)."""
        return "stills" if self.stills else "sequence"

    def _landmarks(self, rgb: np.ndarray, time: float) -> tuple[np.ndarray | None, float | None]:
        """(landmarks, visibility) of the frame; visibility reads the raw landmarks (smoothing lags a hand)."""
        if self.stills:
            result = self.tracker.process_image(rgb)
            if self.visibility is not None:
                self.visibility.reset()      # a photo's visibility must not lean on the photo before
            seen = None if self.visibility is None else self.visibility.update(rgb, result.landmarks)
            return (result.landmarks if result.face_found else None), seen
        result = self.tracker.update(rgb)
        seen = None if self.visibility is None else self.visibility.update(rgb, result.landmarks)
        if not result.face_found:
            if self.smoothing is not None:
                self.smoothing.reset()       # a face found later must not glide in from the old position
            return None, seen
        if self.smoothing is not None:
            return self.smoothing(result.landmarks, time), seen
        return result.landmarks, seen

    def _ensure_neutral(self, landmarks: np.ndarray) -> bool:
        if self.neutral is not None:
            return True
        self._neutral_samples.append(landmarks)
        if len(self._neutral_samples) >= self.neutral_frames:
            self.neutral = make_neutral(np.array(self._neutral_samples))
            return True
        return False

    def analyze(self, rgb: np.ndarray, time: float = 0.0, index: int = 0) -> FrameAnalysis:
        """Analyze one RGB frame (h, w, 3) uint8 taken at ``time`` seconds."""
        landmarks, seen = self._landmarks(rgb, time)
        eyes = self._eyes(rgb, landmarks)
        if landmarks is None or not self._ensure_neutral(landmarks):
            self._reading = None         # a face found again gets a fresh network reading
            filtered = (np.full(len(CLASSES), 1.0 / len(CLASSES)) if self.stills
                        else self.temporal.update(None)[0])
            # no label without a face (or before the neutral is known): say so rather than repeat the last one
            return FrameAnalysis(time, index, landmarks is not None, landmarks, None, None, None, None, None,
                                 filtered, None, visibility=seen, adapted=self._adapted(), eyes=eyes)
        values, fit = features(landmarks, self.neutral)
        rotation = head_rotation(fit)
        appearance = None if self.appearance is None else self._network(rgb, landmarks)
        euler = to_euler_degrees(rotation)
        probabilities = self._classify(values, appearance, euler)
        if self.adapt_neutral:
            self._adapt(landmarks, probabilities)
        if self.stills:
            filtered, label = probabilities.copy(), int(probabilities.argmax())
        else:
            filtered, label = self.temporal.update(probabilities, 1.0 if seen is None else seen)
        return FrameAnalysis(time, index, True, landmarks, values, to_quaternion(rotation), euler, probabilities,
                             CLASSES[int(probabilities.argmax())], filtered, CLASSES[label], appearance, seen,
                             self._adapted(), eyes)

    def _eyes(self, rgb: np.ndarray, landmarks: np.ndarray | None) -> EyeState | None:
        """The eyes of this frame against the user's eyes' neutral (None: no face, no neutral yet, or no tracking)."""
        if self.eyes is None:
            return None
        if landmarks is None or self.stills:
            self.eyes.reset()            # a face found again (or another photo) is read afresh
            if landmarks is None:
                return None
        reading, fresh = self.eyes.update(rgb, landmarks)
        if self.eye_neutral is not None:
            return eye_state(reading, self.eye_neutral, fresh)
        if self.stills:                  # photos are not a run: each against the first (as the landmarks)
            self.eye_neutral = make_eye_neutral(reading)
            return eye_state(reading, self.eye_neutral, fresh)
        return eye_state(reading, self._running_eyes.update(reading, fresh), fresh)

    def _network(self, rgb: np.ndarray, landmarks: np.ndarray) -> np.ndarray:
        """The network's (7,) reading of this face: fresh, or the last one while it is younger than
        ``network_every`` frames (sequences only)."""
        if self.stills or self._reading is None or self._reading_age + 1 >= self.network_every:
            self._reading, self._reading_age = self.appearance.read(rgb, landmarks).net_probabilities, 0
        else:
            self._reading_age += 1
        return self._reading

    def _adapted(self) -> int | None:
        """Frames that have moved the running neutral so far (None: no adaptation)."""
        if not self.adapt_neutral:
            return None
        return self.adaptation.frames if self.adaptation is not None else 0

    def _adapt(self, landmarks: np.ndarray, probabilities: np.ndarray) -> None:
        """Feed the running neutral; the next frame is measured against it."""
        from .neutral_adaptation import NeutralAdaptation

        if self.adaptation is None:
            self.adaptation = NeutralAdaptation(self.neutral, neutral_index=CLASSES.index("neutral"))
        self.adaptation.update(landmarks, probabilities)
        self.neutral = self.adaptation.neutral

    def _classify(self, values: np.ndarray, appearance: np.ndarray | None, euler: np.ndarray) -> np.ndarray:
        """The classifier's (5,) probabilities of one frame; a pose-compensated calibration also gets the pose."""
        appearance = None if appearance is None else appearance[None]
        if getattr(self.classifier, "uses_head_pose", False):
            return self.classifier.predict_proba(values[None], appearance, head_pose=euler[None])[0]
        return self.classifier.predict_proba(values[None], appearance)[0]
