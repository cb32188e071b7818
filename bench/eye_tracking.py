"""Eye tracking: per-frame cost of blink + gaze on one core, and openness on the sample videos (open vs shut eyes).

    python bench/pinned.py bench/eye_tracking.py      # with EA_BENCH_CPU=1 EA_BENCH_ONE_THREAD=1 (run_all sets them)

Timed per frame, over every frame of both sample videos (640x360) on their tracked landmarks (tracking itself
is not timed): the two eye crops alone; the network's full path (crops + iris network on both eyes in one
batch + mapping back + openness and gaze maths); the neutral-relative state (maths alone); and the
``EyeTracker`` settings that run the network on some frames only (their time includes everything on the
per-frame path: crops, lid profiles, the trigger, the network where it runs, the maths), with what they cost
in blink fidelity: the shut-eye frames of the every-frame reading that they read open, even 2 frames later,
and the open frames they read shut (a reopening seen late). The default's lid-change threshold was chosen on
the crying video's first half (frames 0-235, the development part: the sweep printed); the crying video's
second half and the smile video are held out. Last, the gaze on the crying video where she looks aside.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import figures
from common import SHARED, VIDEOS, one_thread, track_video

#: shut and open frames checked on the eye crops (tests/core/test_eyes.py uses the same)
SAD_CLOSED, SAD_OPEN = range(30, 86), range(150, 240)
SMILE_NEUTRAL, SMILE_BLINK = range(0, 16), 27
#: where the crying woman looks to the image's left and to its right (tests/core/test_eyes.py uses the same)
SAD_LOOKS_LEFT = range(146, 171)
SAD_LOOKS_RIGHT = (*range(190, 196), *range(226, 232), *range(298, 303))
#: the crying video's frames the default lid-change threshold was chosen on; the rest of it is held out
DEVELOPMENT = range(0, 236)


def timed(fn, items, repeats: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-item wall time and this thread's CPU time in ms of ``fn(*item)``, ``repeats`` passes in order (state
    carries between items). The CPU time leaves out the time other processes take the core (a busy machine)."""
    wall, cpu = [], []
    for _ in range(repeats):
        for item in items:
            start, start_cpu = time.perf_counter(), time.thread_time()
            fn(*item)
            wall.append(time.perf_counter() - start)
            cpu.append(time.thread_time() - start_cpu)
    return np.array(wall) * 1000, np.array(cpu) * 1000


def show(name: str, times: tuple[np.ndarray, np.ndarray], key: str | None = None, what: str | None = None) -> None:
    ms, cpu = times
    if key:
        figures.samples(key, ms, "ms", what or name)
    print(f"{name:<58} median {np.median(ms):6.3f} ms  mean {ms.mean():6.3f} ms  p95 {np.percentile(ms, 95):6.3f} ms"
          f"   (CPU time: mean {cpu.mean():6.3f} ms)")


def blink_errors(reading: np.ndarray, truth: np.ndarray, neutral, frames, lag: int = 2) -> tuple[int, int, int]:
    """Over ``frames``: (shut frames of ``truth`` that ``reading`` does not read shut within ``lag`` frames, shut
    frames, open frames of ``truth`` that ``reading`` reads shut)."""
    from emotional_avatar.landmarks.eyes import eye_state

    shut_truth = np.array([eye_state(r, neutral).blink.min() > 0.5 for r in truth])
    shut = np.array([eye_state(r, neutral).blink.min() > 0.5 for r in reading])
    frames = np.asarray(list(frames))
    missed = sum(1 for i in frames[shut_truth[frames]] if not shut[i:i + lag + 1].any())
    return missed, int(shut_truth[frames].sum()), int((shut[frames] & ~shut_truth[frames]).sum())


def gaze_lag(reading: np.ndarray, truth: np.ndarray, neutral) -> np.ndarray:
    """|(yaw, pitch)| difference in degrees of the eyes' mean gaze between ``reading`` and ``truth`` (n, 2), on
    the frames both read an open eye on."""
    from emotional_avatar.landmarks.eyes import eye_state

    pairs = [(eye_state(r, neutral).mean_gaze, eye_state(t, neutral).mean_gaze) for r, t in zip(reading, truth)]
    return np.array([np.abs(a - b) for a, b in pairs if a is not None and b is not None])


def tracked(tracker, items) -> tuple[np.ndarray, np.ndarray]:
    """The tracker's readings (n, 2, 3) and whether the network ran (n,) over a video, from a fresh start."""
    tracker.reset()
    out = [tracker.update(r, m) for r, m in items]
    return np.array([reading for reading, _ in out]), np.array([fresh for _, fresh in out])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2, help="passes over the frames per line")
    repeats = parser.parse_args().repeats
    one_thread()
    from emotional_avatar.capture import VideoSource
    from emotional_avatar.landmarks.eyes import (IRIS_EVERY, LID_CHANGE, EyeTracker, eye_state, lid_profiles,
                                                 make_eye_neutral, read_eyes)
    from emotional_avatar.landmarks.iris import IrisModel, eye_crop_maps

    model = IrisModel()
    videos = {}
    for video in VIDEOS:
        marks, found, _, _ = track_video(video)
        rgb = [f.rgb for f in VideoSource(SHARED / "video" / video)]
        videos[video] = [(r, m) for r, m, ok in zip(rgb, marks, found) if ok]
    items = [item for video in VIDEOS for item in videos[video]]
    print(f"{len(items)} tracked frames of {', '.join(VIDEOS)} (640x360), cv2.setNumThreads(1)")

    show("eye crops only (2 x 64x64 warps)", timed(lambda r, m: model.crops(r, eye_crop_maps(m)), items, repeats))
    show("eye crops + lid profiles (a frame the network skips)",
         timed(lambda r, m: lid_profiles(model.crops(r, eye_crop_maps(m))), items, repeats))
    show("iris network path: crops + network (both eyes) + maths", timed(lambda r, m: read_eyes(model, r, m), items,
         repeats), "eyes_every_frame_ms", "blink + gaze with the iris network on every frame: 2 eye crops, one "
         "batch of 2 through the network, points back to the image, openness and gaze")
    readings = {video: np.array([read_eyes(model, r, m) for r, m in videos[video]]) for video in VIDEOS}
    neutral = make_eye_neutral(readings[VIDEOS[0]][:5])
    show("neutral-relative state only (blink, gaze)", timed(lambda r: eye_state(r, neutral), [(r,) for r in
         readings[VIDEOS[1]]], repeats))

    parts = {"crying 0-235 (development)": (VIDEOS[1], DEVELOPMENT),
             "crying 236-471 (held out)": (VIDEOS[1], range(236, len(videos[VIDEOS[1]]))),
             "smile (held out)": (VIDEOS[0], range(len(videos[VIDEOS[0]])))}
    neutrals = {video: make_eye_neutral(readings[video][:5]) for video in VIDEOS}

    print("\nthe lid-change threshold on the development part (network at least every 10th frame, untimed):")
    for change in (0.2, 0.25, 0.3, 0.35, 0.4):
        reading, ran = tracked(EyeTracker(model, every=10, change=change), videos[VIDEOS[1]])
        missed, shut, late = blink_errors(reading, readings[VIDEOS[1]], neutrals[VIDEOS[1]], DEVELOPMENT)
        print(f"  change > {change:.2f}: network on {ran[list(DEVELOPMENT)].mean():.0%} of frames, shut frames "
              f"read open (even 2 frames later) {missed} of {shut}, open frames read shut {late}")

    print("\nrunning the network on some frames only (EyeTracker), both videos in a row:")
    for label, every, change in (("network every frame (every=1)", 1, None),
                                 (f"default: lid profile change > {LID_CHANGE}, or every {IRIS_EVERY}th",
                                  IRIS_EVERY, LID_CHANGE),
                                 ("fixed: every 5th frame", 5, None), ("fixed: every 10th frame", 10, None)):
        eyes = EyeTracker(model, every=every, change=change)
        costs, outs = [], {}
        for video in VIDEOS:
            eyes.reset()
            costs.append(timed(eyes.update, videos[video], repeats))
            outs[video] = tracked(eyes, videos[video])
        ms = tuple(np.concatenate([cost[i] for cost in costs]) for i in (0, 1))
        key = "eyes_default_ms" if change else f"eyes_every_{every}_ms"
        show(f"  {label}", ms, key, f"blink + gaze, {label}; the mean is the cost a frame over a sequence")
        ran = np.concatenate([outs[video][1] for video in VIDEOS])
        print(f"    network on {ran.mean():.0%} of frames (smile {outs[VIDEOS[0]][1].mean():.0%}, crying "
              f"{outs[VIDEOS[1]][1].mean():.0%})")
        for part, (video, frames) in parts.items():
            missed, shut, late = blink_errors(outs[video][0], readings[video], neutrals[video], frames)
            lag = gaze_lag(outs[video][0][list(frames)], readings[video][list(frames)], neutrals[video])
            median, p90 = np.median(lag, axis=0), np.percentile(lag, 90, axis=0)
            print(f"    {part:<28} shut frames read open (even 2 frames later) {missed} of {shut}, "
                  f"open frames read shut {late}; gaze off the every-frame reading (yaw, pitch) median "
                  f"{median[0]:.1f}, {median[1]:.1f} deg, p90 {p90[0]:.1f}, {p90[1]:.1f}")

    print("\nopenness (lid gap / eye width), both eyes; FaceMesh's own lids (159/145, 386/374) beside:")
    for video, name, frames in ((VIDEOS[0], "smile: neutral frames 0-15", SMILE_NEUTRAL),
                                (VIDEOS[0], "smile: the blink, frame 27", [SMILE_BLINK]),
                                (VIDEOS[1], "crying: eyes wide open, 150-239", SAD_OPEN),
                                (VIDEOS[1], "crying: eyes shut, 30-85", SAD_CLOSED)):
        open_ = readings[video][list(frames), :, 0]
        marks = np.array([m for _, m in videos[video]])[list(frames)]
        lids = np.stack([np.linalg.norm(marks[:, u, :2] - marks[:, d, :2], axis=1)
                         / np.linalg.norm(marks[:, o, :2] - marks[:, i, :2], axis=1)
                         for u, d, o, i in ((159, 145, 33, 133), (386, 374, 263, 362))], axis=1)
        print(f"  {name:<34} iris network median {np.median(open_):.3f} (p5 {np.percentile(open_, 5):.3f}, "
              f"p95 {np.percentile(open_, 95):.3f})   FaceMesh lids median {np.median(lids):.3f}")
        figures.value(f"openness_{name.split(':')[0]}_{frames[0]}", float(np.median(open_)), "eye widths",
                      f"median openness, {name}")

    print("\ngaze on the crying video (network every frame, the eyes' mean, degrees relative to her first 5 frames):")
    gaze = readings[VIDEOS[1]][:, :, 1:].mean(axis=1) - neutrals[VIDEOS[1]].reading[:, 1:].mean(axis=0)
    for name, frames in (("looking to the image's left, 146-170", SAD_LOOKS_LEFT),
                         ("looking to the image's right, 190-302", SAD_LOOKS_RIGHT)):
        yaw, pitch = np.median(gaze[list(frames)], axis=0)
        print(f"  {name:<40} yaw median {yaw:6.1f}   pitch median {pitch:6.1f}")


if __name__ == "__main__":
    main()
