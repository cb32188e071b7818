"""The calibration wizard: "make a happy face", a countdown, frames recorded per class, then training.

Every expression is recorded in ``takes`` short takes, in rounds (neutral, happy, ..., then neutral,
happy, ... again), so that the validation can leave whole takes out and no class sits in one stretch
of time: a classifier that only learnt the time in the recording then scores at chance and is refused.

Runs on its own worker thread, reading every frame of the source (a camera delivers them at its own
rate; a video as fast as it decodes). The countdown is measured in the source's frame time, so a
recorded video walks through the wizard exactly as the person in it did in front of the camera.
"""

from __future__ import annotations

import logging
import threading
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError
from ..expression import CLASSES
from ..landmarks.tracker import CROP_SHIFTS

log = logging.getLogger(__name__)

PROMPTS = {"neutral": "Relax: a neutral face", "happy": "Make a happy face", "angry": "Make an angry face",
           "surprised": "Make a surprised face", "sad": "Make a sad face"}
#: while recording: the calibration learns how the user's head turns move the measures (pose compensation)
RECORDING_HINT = ", turning your head a little"


@dataclass
class WizardStatus:
    """What the panel shows. ``stage``: countdown, recording, training, done, failed, stopped."""

    stage: str = "starting"
    label: str = ""
    prompt: str = ""
    countdown: float = 0.0            # seconds left before recording starts
    recorded: int = 0                 # frames with a face recorded for ``label``
    per_class: int = 0
    counts: dict = field(default_factory=dict)
    message: str = ""
    take: int = 0                     # 1-based take of ``label`` being recorded
    takes: int = 1


class CalibrationWizard:
    """Guided recording of ``labels`` (neutral first: the features are measured against it) and training.

    ``make_source()`` is called on the worker; ``frames_per_class`` frames with a face are kept per label,
    in ``takes`` takes recorded in rounds, each after a ``countdown`` (seconds of frame time). Training
    tests on held-out takes (``calibration.calibrate``: a near-chance result is refused), fits the
    ``UserClassifier`` and saves it to ``out_path`` as JSON; ``report`` and ``status`` tell the result.
    ``preview_interval`` (frame-time seconds) sets how often ``latest_preview()`` gets a new image.
    ``appearance``: True (default) loads an ``AppearanceModel`` on the worker (or pass one) and records the
    expression network's output beside the landmarks; False calibrates on the geometry alone, which is
    faster a frame but misreads expressions stronger than its takes (bench/NOTES.md, issue 19).
    """

    def __init__(self, make_source, out_path, labels=CLASSES, frames_per_class: int = 30, countdown: float = 3.0,
                 tracker=None, preview_interval: float = 0.2, folds: int = 3, appearance=True,
                 crop_shifts: tuple[float, ...] | None = None, takes: int = 2):
        labels = [l for l in CLASSES if l in set(labels)]
        if "neutral" not in labels or len(labels) < 2:
            raise InvalidInputError("calibration needs 'neutral' and at least one other expression")
        if frames_per_class < 3:
            raise InvalidInputError("calibration needs at least 3 frames per expression")
        if not 1 <= takes <= frames_per_class:
            raise InvalidInputError(f"takes per expression must be 1-{frames_per_class} (the frames per "
                                    f"expression), got {takes}")
        self.takes = int(takes)
        # the frames of each take: as even as the total allows, the first takes one longer
        self._take_frames = [frames_per_class // takes + (t < frames_per_class % takes) for t in range(takes)]
        self._steps = [(label, t) for t in range(self.takes) for label in labels]      # rounds
        self._make_source = make_source
        self.out_path = Path(out_path)
        self.labels = labels
        self.frames_per_class = frames_per_class
        self.countdown = countdown
        self.preview_interval = preview_interval
        self.folds = folds
        self._tracker = tracker                      # None: a FaceTracker with crop_shifts, made on the worker
        self._crop_shifts = tracker.crop_shifts if tracker is not None else crop_shifts or CROP_SHIFTS
        self.landmarks: dict[str, list[np.ndarray]] = {l: [] for l in labels}
        self.appearance: dict[str, list[np.ndarray]] = {l: [] for l in labels}   # the network's output per frame
        self.frame_takes: dict[str, list[int]] = {l: [] for l in labels}         # the take of each frame
        self._appearance_model = appearance
        self.report = None
        self.status = WizardStatus(per_class=frames_per_class)
        self._preview = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="emotional-avatar-calibration", daemon=True)

    def start(self) -> "CalibrationWizard":
        self._thread.start()
        return self

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def stop(self, timeout: float = 5.0) -> None:
        """Stop recording (or wait for training to finish) and release the source; safe to call twice."""
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout)

    def latest_preview(self):
        """(flat float32 RGBA pixels, (width, height)) not handed out yet, or None."""
        with self._lock:
            preview, self._preview = self._preview, None
            return preview

    def _set(self, **changes) -> None:
        with self._lock:
            for k, v in changes.items():
                setattr(self.status, k, v)
            self.status.counts = {l: len(v) for l, v in self.landmarks.items()}

    # -- worker -----------------------------------------------------------------------------------
    def _run(self) -> None:
        try:
            if self._record() and not self._stop.is_set():
                self._train()
            elif self.status.stage not in ("failed",):
                self._set(stage="stopped", message="calibration stopped before it finished")
        except Exception as exc:       # shown in the panel and reported by the operator
            log.warning("calibration failed: %s", exc)
            self._set(stage="failed", message=str(exc))

    def _record(self) -> bool:
        from ..appearance import AppearanceModel
        from ..landmarks.tracker import FaceTracker
        from .camera_preview import preview_rgb, to_blender_pixels

        if self._appearance_model is True:
            self._appearance_model = AppearanceModel()
        source = self._make_source()
        try:
            tracker = self._tracker or FaceTracker(crop_shifts=self._crop_shifts)
            tracker.reset()
            step = 0
            begin = None
            next_preview = 0.0
            while step < len(self._steps) and not self._stop.is_set():
                frame = source.read()
                if frame is None:
                    missing = {l: self.frames_per_class - len(self.landmarks[l]) for l in self.labels
                               if len(self.landmarks[l]) < self.frames_per_class}
                    raise InvalidInputError(f"the source ended before the calibration was complete "
                                            f"(still needed: {missing})")
                label, take = self._steps[step]
                prompt = PROMPTS[label] + (f" (take {take + 1} of {self.takes})" if self.takes > 1 else "")
                begin = frame.time if begin is None else begin
                left = self.countdown - (frame.time - begin)
                result = tracker.update(frame.rgb)
                if left > 0:
                    self._set(stage="countdown", label=label, prompt=prompt, countdown=left,
                              recorded=len(self.landmarks[label]), take=take + 1, takes=self.takes)
                    caption = f"{prompt} in {left:.0f}"
                else:
                    if result.face_found:
                        self.landmarks[label].append(result.landmarks)
                        self.frame_takes[label].append(take)
                        if self._appearance_model:
                            self.appearance[label].append(
                                self._appearance_model.read(frame.rgb, result.landmarks).net_probabilities)
                    recorded = len(self.landmarks[label])
                    self._set(stage="recording", label=label, prompt=prompt + RECORDING_HINT,
                              countdown=0.0, recorded=recorded, take=take + 1, takes=self.takes)
                    caption = f"{label} {take + 1}/{self.takes}: {recorded}/{self.frames_per_class}"
                    if recorded >= sum(self._take_frames[:take + 1]):
                        step, begin = step + 1, None
                if frame.time >= next_preview:
                    next_preview = frame.time + self.preview_interval
                    small = preview_rgb(frame.rgb, result.landmarks if result.face_found else None, caption)
                    with self._lock:
                        self._preview = (to_blender_pixels(small), (small.shape[1], small.shape[0]))
            return step == len(self._steps)
        finally:
            source.release()

    def _train(self) -> None:
        from ..expression.calibration import CalibrationRefused, calibrate
        from ..expression.persist import save

        self._set(stage="training", prompt="Training the classifier", message="")
        appearance = self.appearance if self._appearance_model else None
        try:
            classifier, report = calibrate(self.landmarks, appearance, self.folds, self._crop_shifts,
                                           takes=self.frame_takes)
        except CalibrationRefused as refused:
            self.report = refused.report          # the panel shows what was measured, and why it was refused
            raise
        self.out_path.parent.mkdir(parents=True, exist_ok=True)
        save(classifier, self.out_path, report)
        self.report = report
        self._set(stage="done", prompt="Calibration saved",
                  message=f"balanced accuracy {report.balanced_accuracy:.0%} across {report.across}, "
                          f"saved to {self.out_path.name}")
