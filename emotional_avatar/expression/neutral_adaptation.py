"""Adapting the user's neutral across sessions: a slow running estimate while the face looks neutral.

Why: a calibration measures every feature against the neutral face recorded that day. Another day, light
or camera moves where FaceMesh puts the brows, lids and lip corners by a little (on the avatar's renders
a calibration from one session scored 0.75-0.92 in another, against 0.95-0.99 within it: bench/NOTES.md),
and since every class is an offset from the neutral, the whole session reads shifted: a relaxed face as
sad or angry. When live mode sees frames that the classifier itself calls neutral with confidence, their
landmarks (aligned to the calibration's neutral, so head pose does not enter) are averaged into a running
neutral, slowly, and the features are measured against it: the session's own neutral, re-centred.

Safeguards: only frames at least ``threshold`` neutral count; the running estimate moves by ``rate`` of
each such frame (about 1/rate frames to adapt: ~3 s at 30 fps); and it is pulled back to the calibration's
neutral whenever it would move any feature by more than ``max_shift`` eye spans, so a held expression
misread as neutral cannot drag the neutral into itself.
"""

from __future__ import annotations

import numpy as np

from ..landmarks.pose import align_to_neutral
from .features import Neutral, _measures

#: share of the running estimate each neutral-looking frame replaces
RATE = 0.01
#: the classifier's neutral probability a frame needs to count
THRESHOLD = 0.7
#: at most this far (eye spans, any feature) from the calibration's neutral
MAX_SHIFT = 0.03


class NeutralAdaptation:
    """Running neutral: ``update(landmarks, probabilities)`` per analyzed frame, ``neutral`` to measure against.

    ``base`` is the calibration's neutral; ``neutral_index`` the position of "neutral" in the probabilities.
    """

    def __init__(self, base: Neutral, rate: float = RATE, threshold: float = THRESHOLD,
                 max_shift: float = MAX_SHIFT, neutral_index: int = 0):
        self.base = base
        self.rate = float(rate)
        self.threshold = float(threshold)
        self.max_shift = float(max_shift)
        self.neutral_index = int(neutral_index)
        self.reset()

    def reset(self) -> None:
        """Back to the calibration's neutral (a new session, or a new person)."""
        self.neutral = self.base
        self._mean = self.base.landmarks.copy()
        self.frames = 0

    def update(self, landmarks: np.ndarray, probabilities: np.ndarray) -> bool:
        """Take in one frame's landmarks (468, 3) if its probabilities (5,) say neutral; True when it counted."""
        if probabilities is None or probabilities[self.neutral_index] < self.threshold:
            return False
        aligned = align_to_neutral(landmarks, self.base.landmarks)[0]
        mean = (1.0 - self.rate) * self._mean + self.rate * aligned
        measures = _measures(mean, self.base.up)
        shift = np.abs(measures - self.base.measures).max() / self.base.size
        if shift > self.max_shift:
            return False          # not a neutral face of this person: the estimate stays where it was
        self._mean = mean
        # the calibration's up axis and size stay: the features keep their units and their directions
        self.neutral = Neutral(mean, self.base.up, self.base.size, measures)
        self.frames += 1
        return True
