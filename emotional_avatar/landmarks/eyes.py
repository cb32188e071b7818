"""Eyelids and gaze from the iris network's points: openness and gaze angles per eye, relative to the user's neutral.

Per eye, from ``iris.EyePoints`` (both measured in the frame of the eye's own corner line, so a head roll
does not enter):

- openness: the mean gap between five matched upper- and lower-lid contour points over the corner-to-corner
  width. FaceMesh v1's own lid points (159/145, 386/374) hardly move when the eyes close (on the crying
  video 0.28-0.35 of the width open and closed alike, against 0.03-0.06 closed and 0.25-0.34 open from the
  iris network's contour), so openness comes from the iris network only.
- gaze: yaw and pitch in degrees relative to the head, from an eyeball model. The iris centre turns on a
  circle about the eyeball's centre, so its offset from the eye's centre (the corners' midpoint: the corners
  do not move with the gaze, the lid contour's middle does on people, whose lids follow vertical gaze) is
  ``R sin(angle)``, with ``R`` a share of the corner-to-corner width per axis. Anatomy gives one radius for
  both (the entrance pupil ~10.5 mm in front of the centre of rotation, ~30 mm from corner to corner: 0.35),
  but the network's iris centre moves less than the iris: across the eye a little, up and down about half
  (on the avatar's renders the lids, which do not follow the gaze, cover the iris's top looking up and its
  bottom looking down, and the network places the centre in the part it sees). So the radii are those the
  network's points follow, fitted on renders of the default avatar with its eyes turned by known angles
  (``bench/eye_renders.py``'s development set: one light, the head straight; its other lights and head
  poses are the check). People's lids follow vertical gaze and cover less of the iris, so on people the
  pitch may read larger than it is (not measured: no video with known angles). Head yaw shortens the
  offset and the width alike, so the ratio holds with the head turned.

Relative to the neutral (``EyeNeutral``, a few frames of the user looking at the screen): blink is 0 at the
neutral openness and 1 at ``CLOSED_OPENNESS`` (the lid contour's gap when the lids touch: the lashes keep it
above 0); gaze is 0 at the neutral's angles.

Sign conventions (image axes, x to the right, y down): yaw > 0 when the iris moves towards the image's +x,
pitch > 0 when it moves up (towards the image's -y, in the frame of the eye line).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from .iris import (CONTOUR_INNER, CONTOUR_LOWER, CONTOUR_OUTER, CONTOUR_UPPER, EyePoints, IrisModel,
                   eye_crop_maps, to_image)

#: the eyeball model's radius of the network's iris centre's circle per axis, as a share of the
#: corner-to-corner eye width: least squares of the iris centre's offset against the sine of the angle over
#: the development renders of ``bench/eye_renders.py`` (anatomy alone would say 0.35 for both)
YAW_RADIUS_PER_WIDTH = 0.30
PITCH_RADIUS_PER_WIDTH = 0.18
#: openness (lid gap / width) of closed lids as the iris network's contour gives it: 0.03-0.06 on the
#: crying video's closed frames (24-88, 448-471 of sad_to_happy; checked on the crops), lashes included
CLOSED_OPENNESS = 0.05
#: below this blink an eye's iris is too covered for its gaze to be read
GAZE_BLINK_LIMIT = 0.5
#: the network runs at least on one frame in this many (``EyeTracker``), whatever the crops do
IRIS_EVERY = 10
#: ... and on every frame where either eye's lid profile (``lid_profiles``) differs from the one of the
#: network's last run by more than this (mean absolute difference, in the profile's standard
#: deviations). Chosen on the crying video's first half (frames 0-235): 0.20-0.30 miss no shut frame there,
#: 0.35 misses one; the crying video's second half and the smile video are the held-out check
LID_CHANGE = 0.30
#: (rows, columns) of the 64x64 crop the lid profile spans: the lids' travel about the eye line (row 32; a
#: wide-open eye's lids are ~9 rows apart), not the brow above nor the cheek below, which move with
#: expressions; over the iris's columns (the eye spans ~18-46)
LID_ROWS, LID_COLUMNS = slice(20, 44), slice(22, 42)

OPENNESS, YAW, PITCH = 0, 1, 2


def _eye_frames(points: EyePoints) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per eye: the corners' midpoint (2, 2), the unit axis along the corner line towards +x (2, 2), the width (2,)."""
    outer = points.contour[:, CONTOUR_OUTER, :2]
    inner = points.contour[:, CONTOUR_INNER, :2]
    # eye 0 (33/133) has its outer corner on the image's left, eye 1 (362/263) on its right
    left = np.stack([outer[0], inner[1]])
    right = np.stack([inner[0], outer[1]])
    d = right - left
    width = np.hypot(d[:, 0], d[:, 1])
    return (left + right) / 2, d / np.maximum(width, 1e-9)[:, None], width


def measure(points: EyePoints, radii: tuple[float, float] = (YAW_RADIUS_PER_WIDTH, PITCH_RADIUS_PER_WIDTH)
            ) -> np.ndarray:
    """Per eye (openness, yaw, pitch): (2, 3) float64; yaw and pitch in degrees (see the module's conventions).

    Eye 0 is FaceMesh's right eye (33/133), eye 1 its left (362/263). ``radii``: the eyeball model's (yaw,
    pitch) radii in eye widths.
    """
    centre, axis, width = _eye_frames(points)
    normal = np.stack([axis[:, 1], -axis[:, 0]], axis=1)          # the eye line turned towards the image's -y: up
    upper = points.contour[:, CONTOUR_UPPER, :2]
    lower = points.contour[:, CONTOUR_LOWER, :2]
    gap = np.einsum("eki,ei->ek", upper - lower, normal).mean(axis=1)
    offset = points.iris[:, 0, :2] - centre
    width = np.maximum(width, 1e-9)
    sin_yaw = np.einsum("ei,ei->e", offset, axis) / (radii[0] * width)
    sin_pitch = np.einsum("ei,ei->e", offset, normal) / (radii[1] * width)
    yaw = np.degrees(np.arcsin(np.clip(sin_yaw, -1.0, 1.0)))
    pitch = np.degrees(np.arcsin(np.clip(sin_pitch, -1.0, 1.0)))
    return np.stack([np.maximum(gap, 0.0) / np.maximum(width, 1e-9), yaw, pitch], axis=1)


def read_eyes(model: IrisModel, rgb: np.ndarray, landmarks: np.ndarray) -> np.ndarray:
    """Per eye (openness, yaw, pitch) (2, 3) of one RGB image (h, w, 3) uint8 and its FaceMesh landmarks (468, 3).

    Runs the iris network once (both eyes in one batch). Eye 0 is FaceMesh's right eye, eye 1 its left.
    """
    return measure(model.run(rgb, landmarks))


@dataclass(frozen=True)
class EyeNeutral:
    """The user's eyes looking at the screen: per eye (openness, yaw, pitch) (2, 3)."""

    reading: np.ndarray


def make_eye_neutral(readings: np.ndarray) -> EyeNeutral:
    """The neutral from one reading (2, 3) or several (n, 2, 3) (their median: a blink among them does not count)."""
    readings = np.asarray(readings, dtype=np.float64)
    return EyeNeutral(np.median(readings, axis=0) if readings.ndim == 3 else readings.copy())


#: the running neutral remembers the readings of this many network runs (the network runs on ~20% of the frames
#: of a moving face: some 15 s at 30 fps), so the straight-ahead gaze is the recent typical one: the avatar shows
#: where the eyes move, not a long-held offset (the crying woman looks down for 10 s, then laughs at the camera)
NEUTRAL_MEMORY = 90
#: the eyes' open level is this quantile of the openness seen: blinks, squints and shut eyes are the exceptions
OPEN_QUANTILE = 0.9
#: ... and at least this (of the eye's width; people's open eyes measure 0.25-0.35 on the sample videos): a run
#: that starts with the eyes shut does not take shut for open
MIN_OPEN = 0.15


class RunningEyeNeutral:
    """The user's eyes' neutral learnt as the run goes, for when no neutral was given.

    A first frame is a poor neutral for the eyes: a crying woman's first frames are shut eyes looking down, so
    every later open eye read as wide and every gaze as up (the avatar rolled its eyes as she laughed). An
    absolute gaze (no neutral) is no better: at the camera, people's eyes read 15-35 degrees up (the corners
    sit below the iris's centre), differently from photo to video. Instead the open level is an upper quantile of the
    openness seen lately (floored by ``MIN_OPEN``), and the straight-ahead gaze the median gaze of the open
    eyes seen lately (a user mostly looks at the screen). Updated on fresh readings only.
    """

    def __init__(self, memory: int = NEUTRAL_MEMORY):
        self._readings: deque[np.ndarray] = deque(maxlen=memory)
        self.neutral: EyeNeutral | None = None

    def update(self, reading: np.ndarray, fresh: bool = True) -> EyeNeutral:
        if fresh or self.neutral is None:
            self._readings.append(np.asarray(reading, dtype=np.float64))
            readings = np.array(self._readings)                              # (n, 2, 3)
            openness = np.maximum(np.quantile(readings[:, :, OPENNESS], OPEN_QUANTILE, axis=0), MIN_OPEN)
            gaze = np.empty((2, 2))
            for eye in range(2):
                open_eye = readings[readings[:, eye, OPENNESS] >= 0.5 * openness[eye], eye, YAW:]
                gaze[eye] = np.median(open_eye if len(open_eye) else readings[:, eye, YAW:], axis=0)
            self.neutral = EyeNeutral(np.column_stack([openness, gaze]))
        return self.neutral


@dataclass(frozen=True)
class EyeState:
    """One frame's eyes relative to the user's neutral (eye 0 FaceMesh's right eye, eye 1 its left).

    reading (2, 3): per eye the raw (openness, yaw, pitch). blink (2,): 0 at the neutral openness, 1 closed.
    gaze (2, 2): per eye (yaw, pitch) in degrees minus the neutral's. gaze_valid (2,): whether that eye is open
    enough for its gaze to be read. fresh: whether the network ran on this frame (else the last reading).
    """

    reading: np.ndarray
    blink: np.ndarray
    gaze: np.ndarray
    gaze_valid: np.ndarray
    fresh: bool

    @property
    def mean_gaze(self) -> np.ndarray | None:
        """(yaw, pitch) of the eyes together (the mean of those open enough), or None when both are closed."""
        if not self.gaze_valid.any():
            return None
        return self.gaze[self.gaze_valid].mean(axis=0)


def eye_state(reading: np.ndarray, neutral: EyeNeutral, fresh: bool = True) -> EyeState:
    """``EyeState`` of a reading (2, 3) against the user's neutral."""
    open_span = np.maximum(neutral.reading[:, OPENNESS] - CLOSED_OPENNESS, 1e-6)
    blink = np.clip((neutral.reading[:, OPENNESS] - reading[:, OPENNESS]) / open_span, 0.0, 1.0)
    gaze = reading[:, YAW:] - neutral.reading[:, YAW:]
    return EyeState(reading, blink, gaze, blink < GAZE_BLINK_LIMIT, fresh)


def lid_profiles(crops: np.ndarray) -> np.ndarray:
    """Per eye crop (2, 64, 64, 3) uint8: the grey level of each row over the iris's columns, as (2, 24) float32
    standard scores.

    A blink moves the lids across these rows: the dark band of the iris and lashes narrows to the lash line,
    skin covers the rest. Head motion barely changes the profile: the crops follow the eye corners, so a turn
    or a tilt moves the eye inside the crop by a pixel or so; a horizontal saccade moves the iris along the
    rows, not across them; the standard scores take out the light's brightness and contrast.
    """
    rows = crops[:, LID_ROWS, LID_COLUMNS].mean(axis=(2, 3), dtype=np.float32)
    rows -= rows.mean(axis=1, keepdims=True)
    return rows / (rows.std(axis=1, keepdims=True) + 1e-3)


class EyeTracker:
    """Reads both eyes frame by frame, running the iris network only where the lids may have moved.

    The eye crops and their lid profiles cost ~0.1 ms, the network ~3.6 ms (both eyes) on one core. The
    network runs when either eye's lid profile (``lid_profiles``) differs from the one of the network's last
    run by more than ``change`` (a blink, lids drooping), and at least once every ``every`` frames (a saccade,
    which leaves the lid profile alone, is seen within ``every`` frames); on other frames its last reading is
    reused. ``every=1`` runs the network on every frame; ``change=None`` on one frame in ``every`` exactly
    (a blink between two runs is missed).
    """

    def __init__(self, model: IrisModel | None = None, every: int = IRIS_EVERY,
                 change: float | None = LID_CHANGE):
        if int(every) != every or every < 1:
            raise ValueError(f"every must be a whole number of frames >= 1, got {every}")
        self.model = model or IrisModel()
        self.every = int(every)
        self.change = None if change is None else float(change)
        self.reset()

    def reset(self) -> None:
        """Forget the last reading (the face was lost)."""
        self._profiles: np.ndarray | None = None     # lid profiles of the crops the network last saw
        self._reading: np.ndarray | None = None
        self._age = 0

    def update(self, rgb: np.ndarray, landmarks: np.ndarray) -> tuple[np.ndarray, bool]:
        """Per eye (openness, yaw, pitch) (2, 3) of this frame, and whether the network ran on it."""
        maps = eye_crop_maps(landmarks)
        crops = self.model.crops(rgb, maps)
        profiles = lid_profiles(crops)
        if self._reading is not None and self._age + 1 < self.every:
            if self.change is None or float(np.abs(profiles - self._profiles).mean(axis=1).max()) <= self.change:
                self._age += 1
                return self._reading, False
        points = to_image(*self.model.run_crops(crops), maps)
        self._reading, self._profiles, self._age = measure(points), profiles, 0
        return self._reading, True
