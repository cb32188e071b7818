"""A bake's analysis half: every frame of a video analyzed and stepped, the channels to key collected as arrays.

No bpy here, so it runs on a worker thread; the Blender side writes the keyframes from the report.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import AvatarError
from .pipeline import run_frames


@dataclass
class BakeReport:
    """What a bake did: counts, timings, and the baked channels for checks and contact sheets."""

    frames: int = 0
    faces: int = 0
    seconds: float = 0.0
    stage_seconds: dict = field(default_factory=dict)
    labels: dict = field(default_factory=dict)
    times: np.ndarray | None = None               # (T,) video time of each baked frame
    values: list = field(default_factory=list)    # per frame: shape-key name -> value
    label_per_frame: list = field(default_factory=list)
    live: np.ndarray | None = None                # (T, 100, 3) live handle motion (held through lost faces)
    quats: np.ndarray | None = None               # (T, 4) head quaternion (held likewise)

    def channel(self, name: str) -> np.ndarray:
        """One baked shape-key channel over the frames."""
        return np.array([v[name] for v in self.values])

    @property
    def fps(self) -> float:
        return self.frames / self.seconds if self.seconds else 0.0


def analyze_for_bake(driver, source, analyzer, cancel=None, progress=None) -> BakeReport:
    """Analysis and the per-frame step for every frame of ``source``: the report with the baked arrays.

    ``driver`` is an AvatarDriver; analysis runs pipelined on a worker. Where no face is found, the live
    handles and the head's quaternion hold their last values (a key has to be written every frame).
    ``progress(done, total)`` follows each frame; a set ``cancel`` event raises AvatarError, as does a
    video without frames.
    """
    report = BakeReport()
    total = max(int(getattr(source, "frame_count", 0) or 0), 1)
    times, live, quats = [], [], []
    last_live = np.zeros((len(driver.avatar_handles), 3), dtype=np.float32)
    last_quat = np.array([1.0, 0.0, 0.0, 0.0])
    t0 = time.perf_counter()
    step_seconds = 0.0
    for result in run_frames(source, analyzer, driver, cancel, pipelined=True):
        drive = result.drive
        last_live = drive.live_handles if drive.live_handles is not None else last_live
        last_quat = drive.head_quaternion if drive.head_quaternion is not None else last_quat
        times.append(result.frame.time)
        report.values.append(drive.values)
        live.append(last_live)
        quats.append(last_quat)
        report.faces += drive.face_found
        report.labels[drive.label] = report.labels.get(drive.label, 0) + 1
        report.label_per_frame.append(drive.label)
        step_seconds += result.finished - result.started
        if progress is not None:
            progress(min(len(times), total), total)
    if cancel is not None and cancel.is_set():
        raise AvatarError("bake cancelled: nothing was written")
    if not times:
        raise AvatarError("the video has no frames")
    report.frames = len(times)
    report.times, report.live, report.quats = np.array(times), np.array(live), np.array(quats)
    report.seconds = time.perf_counter() - t0
    report.stage_seconds = {"analysis+step (overlapped)": report.seconds, "step": step_seconds}
    return report
