"""The per-frame step: one analyzed frame -> shape-key values, live handle motion and head rotation.

Everything that can be is prepared in ``AvatarDriver.__init__`` and ``set_user_neutral``; ``step`` is
array work on 100 handles. Two ways to animate, mixed by ``mirror_mix``:

- emphasised (the paper): each emotion's shape key follows its smoothed probability times ``gain``,
  plus the user's own detail (brow narrowing, mouth opening: Section 5.2) weighted by ``detail_weights``.
  A detail is the part of the live handle motion that the expressions' own patterns do not explain (a
  joint least-squares fit, so the lips parting in a grin count as the grin, not as a mouth opening), and
  it is given only the room the recognised expression leaves it (``DETAIL_ROOM``): a grin's squint pulls
  the brows down, but lowered brows on a smile read as anger;
- mirror: the user's live handle motion (head pose removed, moved onto the avatar by the similarity
  between the user's neutral and the avatar's handles) drives the "EA live" key directly.

The eyes (``analysis.eyes``, relative to the user's neutral) drive the blink and gaze keys. The avatar
copies the user as the head rotation does: the similarity from the user's image landmarks to the avatar's
handles is a half turn about x (image x -> the avatar's +x, its own left; image y down -> the avatar's up),
so the eye on the image's +x side (FaceMesh's "left", the user's own left in an unmirrored camera image)
drives "EA blink L", and an iris moving towards the image's +x turns the avatar's eyes to their own left.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..expression import CLASSES
from ..handles.layout import HANDLE_LANDMARKS
from ..geometry.similarity import umeyama
from ..landmarks.pose import align_to_neutral, to_quaternion
from ..landmarks.smoothing import OneEuroFilter
from . import EXPRESSIONS
from .patterns import BLINK_KEYS, DETAIL_KEYS, GAZE_KEY_DEGREES, GAZE_KEYS, LIVE_KEY, expression_key

#: ``EyeState`` eye index of each blink key: eye 1 (FaceMesh's left, 362/263) sits on the image's +x side
BLINK_EYE = {"left": 1, "right": 0}
#: without a face the gaze returns to straight ahead by this share per frame
GAZE_RELAX = 0.3


#: How much of each user detail an expression leaves room for (neutral: all of it), after the FACS prototypes.
#: Brow narrowing (AU4) belongs to anger and sadness and contradicts happiness and surprise (AU1+2 raise the
#: brows). A jaw drop (AU26) belongs to surprise and a shout; a smile parts the lips (AU25) without dropping
#: the jaw, and a laugh's jaw drop on the avatar's grin read as a shout; crying opens the mouth a little.
DETAIL_ROOM: dict[str, dict[str, float]] = {
    "happy": {"brow_narrow": 0.0, "mouth_open": 0.25},
    "angry": {"brow_narrow": 1.0, "mouth_open": 1.0},
    "surprised": {"brow_narrow": 0.0, "mouth_open": 1.0},
    "sad": {"brow_narrow": 1.0, "mouth_open": 0.5},
}


@dataclass(frozen=True)
class DriveSettings:
    """User-facing controls of the per-frame step.

    Frozen: the main thread changes them by putting a new object in ``AvatarDriver.settings`` (one
    reference assignment), so ``step`` on the worker always reads one consistent snapshot, never a gain
    from one tick and a mirror mix from the next."""

    gain: float = 1.0                  # emotion intensity: 1 = as recognised, >1 exaggerates
    mirror_mix: float = 0.0            # 0 = emphasised expressions only, 1 = mirror the user only
    smoothing: float = 0.5             # 0 = none, towards 1 = slower (exponential, per frame)
    detail_weights: dict[str, float] = field(default_factory=lambda: {"brow_narrow": 1.0, "mouth_open": 1.0})
    head_rotation: bool = True
    key_tolerance: float = 0.0         # bake: drop keys reproduced within this (0 = a key every frame)
    blink: bool = True                 # the eyelids follow the user's (off: the blink keys stay 0)
    gaze: bool = True                  # the eyes look where the user's look (off: the gaze keys stay 0)


@dataclass(frozen=True)
class DriveFrame:
    """What the Blender side applies for one frame."""

    values: dict[str, float]           # shape-key name -> value
    live_handles: np.ndarray | None    # (100, 3) float32 avatar-frame handle motion for the live key at value 1
    head_quaternion: np.ndarray | None # (w, x, y, z) rotation in the avatar's frame, relative to neutral
    label: str | None
    face_found: bool


class AvatarDriver:
    """Turns ``FrameAnalysis`` results into ``DriveFrame`` s for one avatar."""

    def __init__(self, avatar_handles: np.ndarray, detail_patterns: dict[str, np.ndarray],
                 settings: DriveSettings | None = None, expression_patterns: dict[str, np.ndarray] | None = None):
        """``detail_patterns``: detail name -> (100, 3) avatar-frame pattern; ``expression_patterns``: expression
        name -> its peak pattern, which the details are fitted beside (None: the details alone)."""
        self.avatar_handles = np.asarray(avatar_handles, dtype=np.float64)
        self.settings = settings or DriveSettings()
        self._details, self._detail_rows = self._detail_fit(detail_patterns, expression_patterns or {})
        self._room = np.array([[DETAIL_ROOM[e].get(name, 1.0) for name in self._details.values()]
                               for e in EXPRESSIONS]).reshape(len(EXPRESSIONS), len(self._details))
        self._class_of = [CLASSES.index(e) for e in EXPRESSIONS]
        self._weights = np.zeros(len(EXPRESSIONS))
        # the first frame with a face takes its weights as they are: smoothing is against jitter, and fading
        # in from neutral would key a bake's first frames neutral while the person already cries
        self._fresh = True
        self._last_details: dict[str, float] = {}     # detail key values of the last fully seen frame
        self._neutral: np.ndarray | None = None
        self._to_avatar = np.eye(3)                 # linear part of user-neutral -> avatar similarity
        self._rotation_frame = np.eye(3)            # rotation part, for the head rotation
        # gaze (yaw, pitch) degrees, filtered against the iris network's jitter: a still eye holds still, a
        # saccade (hundreds of degrees a second) opens the filter; blinks are not filtered (100-150 ms)
        self._gaze_filter = OneEuroFilter(min_cutoff=1.5, beta=0.05)
        self._gaze = np.zeros(2)
        self._blink = np.zeros(2)

    @staticmethod
    def _detail_fit(details: dict[str, np.ndarray], expressions: dict[str, np.ndarray]):
        """({detail key: detail name}, rows (d, 300)): row i times the flattened live motion is detail i's
        coefficient in the least-squares fit of the motion by the detail and expression patterns together."""
        keys = {DETAIL_KEYS[name]: name for name in details}
        columns = [np.ravel(details[name]) for name in keys.values()]
        columns += [np.ravel(p) for p in expressions.values()]
        if not columns:
            return keys, np.zeros((0, 3 * len(HANDLE_LANDMARKS)))
        return keys, np.linalg.pinv(np.stack(columns, axis=1))[:len(keys)]

    # -- set-up, once per user neutral ----------------------------------------------------------
    def set_user_neutral(self, neutral_landmarks: np.ndarray) -> None:
        """The user's neutral (468, 3) image landmarks: fixes the user -> avatar similarity."""
        neutral = np.asarray(neutral_landmarks, dtype=np.float64)
        fit = umeyama(neutral[HANDLE_LANDMARKS], self.avatar_handles)
        self._neutral = neutral
        self._to_avatar = fit.scale * fit.rotation
        self._rotation_frame = fit.rotation
        self._weights[:] = 0.0
        self._fresh = True
        self._gaze[:] = 0.0
        self._gaze_filter.reset()

    def _room_now(self) -> np.ndarray:
        """(d,) the room the current expression mix leaves each detail: neutral's share leaves it all."""
        shares = np.clip(self._weights, 0.0, 1.0)
        neutral = max(0.0, 1.0 - float(shares.sum()))
        return neutral + shares @ self._room

    @property
    def has_neutral(self) -> bool:
        """Whether ``set_user_neutral`` has been called (live motion needs it)."""
        return self._neutral is not None

    # -- per frame ------------------------------------------------------------------------------
    def step(self, analysis) -> DriveFrame:
        """One frame. Without a face the emotion weights relax towards neutral, ``live_handles`` is None
        (the live key keeps its last shape) and so is the head rotation. With the face partly hidden
        (``analysis.low_confidence``: a hand over the mouth) the landmarks under the hand are guesses, so
        the live shape and the detail keys hold their last values; the head still turns."""
        s = self.settings                  # one snapshot for the whole frame (see DriveSettings)
        found = bool(analysis.face_found and analysis.landmarks is not None and analysis.probabilities is not None)
        target = np.zeros(len(EXPRESSIONS))
        if found:
            target = np.clip(np.asarray(analysis.filtered)[self._class_of] * s.gain, 0.0, 1.5)
        alpha = np.clip(s.smoothing, 0.0, 0.99)
        if found and self._fresh:
            alpha, self._fresh = 0.0, False
        self._weights = alpha * self._weights + (1 - alpha) * target
        emphasis = 1.0 - np.clip(s.mirror_mix, 0.0, 1.0)
        values = {expression_key(e): float(emphasis * w) for e, w in zip(EXPRESSIONS, self._weights)}

        live, rotation = None, None
        if found and self._neutral is not None:
            aligned, fit = align_to_neutral(analysis.landmarks, self._neutral)
            if getattr(analysis, "low_confidence", False):
                values.update(self._last_details)
            else:
                live = ((aligned[HANDLE_LANDMARKS] - self._neutral[HANDLE_LANDMARKS]) @ self._to_avatar.T)
                live = live.astype(np.float32)
                coefficients = np.clip(self._detail_rows @ live.ravel(), 0.0, 1.5)
                for (key, name), coefficient, room in zip(self._details.items(), coefficients, self._room_now()):
                    values[key] = emphasis * s.detail_weights.get(name, 0.0) * float(room * coefficient)
                self._last_details = {key: values[key] for key in self._details}
            if s.head_rotation:
                head = fit.rotation.T                          # image frame, relative to the neutral
                frame = self._rotation_frame
                rotation = to_quaternion(frame @ head @ frame.T)
        values.update(self._eye_values(analysis, found, s))
        values[LIVE_KEY] = float(np.clip(s.mirror_mix, 0.0, 1.0))
        for key in self._details:
            values.setdefault(key, 0.0)
        return DriveFrame(values, live, rotation, analysis.label, found)

    def _eye_values(self, analysis, found: bool, s: DriveSettings) -> dict[str, float]:
        """Blink and gaze key values. No face (or no eye reading): eyes open, the gaze relaxes to straight
        ahead. Both eyes closed: the gaze holds (the iris is hidden). A face seen only in part still drives
        the eyes: the eyes are read from their own crops, and the face's visibility speaks of the mouth (a hand
        over it held a crying woman's shut eyes shut for the 100 frames she looked up, eyes open)."""
        eyes = getattr(analysis, "eyes", None)
        if not found or eyes is None:
            self._blink[:] = 0.0
            self._gaze *= 1.0 - GAZE_RELAX
            self._gaze_filter.reset()            # a face found again must not glide in from the old gaze
        else:
            self._blink = np.asarray(eyes.blink, dtype=np.float64).copy()
            gaze = eyes.mean_gaze
            if gaze is not None:
                self._gaze = self._gaze_filter(gaze, float(analysis.time))
        values = {key: float(self._blink[BLINK_EYE[side]]) if s.blink else 0.0 for side, key in BLINK_KEYS.items()}
        # image yaw > 0 (towards the image's +x) is the avatar's left; pitch > 0 is up for both
        left, up = (self._gaze / GAZE_KEY_DEGREES) if s.gaze else (0.0, 0.0)
        values[GAZE_KEYS["left"]] = float(np.clip(left, 0.0, 1.0))
        values[GAZE_KEYS["right"]] = float(np.clip(-left, 0.0, 1.0))
        values[GAZE_KEYS["up"]] = float(np.clip(up, 0.0, 1.0))
        values[GAZE_KEYS["down"]] = float(np.clip(-up, 0.0, 1.0))
        return values
