"""Does the avatar blink when its input blinks, and look where its input looks? A round trip through renders.

Run with the project's bpy environment from the project root:

    .venv/blender45/bin/python bench/eye_roundtrip.py [--engine workbench] [--size 384] [--out build/eye_roundtrip]

1. **Blink.** The default avatar's own ARKit face units ``eyeBlinkLeft`` / ``eyeBlinkRight`` are rendered as
   a video (``BLINKS``: both eyes, one eye at a time, a slow and a fast blink, open in between), the video is
   baked onto a new default avatar by the product's bake (``operators/jobs.py``), and the baked "EA blink
   L/R" curves are compared with the input: for each eye, each interval where the input's lids are closed
   (weight >= 0.5) against the interval where the baked key is >= 0.5 (start and end, in frames), and the
   frames where the input is open and the bake says closed.
2. **Gaze.** Stills of the default avatar with its eyeballs turned by known angles (the eye objects rotated
   about their centres: the truth, independent of the gaze keys), tracked like camera frames; the gaze the
   tracker reads, relative to the straight-ahead still, against the angle rendered.
Prints both tables and the summary figures (``figures.value``: blink_onset_error_max, blink_release_error_max,
blink_false_closed, gaze_error_median, gaze_error_max).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

FPS = 30
#: (first frame, frames closing, frames closed, frames opening, eyes): a blink is ~100-150 ms closing and opening
BLINKS = ((10, 2, 2, 2, ("left", "right")),        # a normal blink, both eyes
          (30, 1, 1, 1, ("left", "right")),        # a fast one (~100 ms in all)
          (48, 3, 6, 3, ("left", "right")),        # eyes held shut
          (72, 2, 3, 2, ("left",)),                # a wink of the left eye
          (92, 2, 3, 2, ("right",)))               # and of the right
FRAMES = 112
UNITS = {"left": "eyeBlinkLeft", "right": "eyeBlinkRight"}
#: the gaze stills: (yaw, pitch) degrees, + = towards the avatar's own left / up
GAZES = tuple((yaw, pitch) for pitch in (-10.0, 0.0, 10.0) for yaw in (-20.0, -10.0, 0.0, 10.0, 20.0))


def blink_schedule(frames: int = FRAMES, blinks=BLINKS) -> dict[str, np.ndarray]:
    """Per eye, the input's eyeBlink weight in each frame (0 open, 1 closed)."""
    weights = {eye: np.zeros(frames) for eye in UNITS}
    for start, closing, closed, opening, eyes in blinks:
        ramp = np.r_[np.arange(1, closing + 1) / closing, np.ones(closed), 1 - np.arange(1, opening + 1) / opening]
        for eye in eyes:
            weights[eye][start:start + len(ramp)] = ramp[:max(0, frames - start)]
    return weights


def intervals(closed: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) frame of each run of True."""
    edges = np.diff(np.r_[0, closed.astype(int), 0])
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1))


def compare_blinks(truth: np.ndarray, baked: np.ndarray, threshold: float = 0.5) -> dict:
    """Onset and release errors (frames) of each closure of ``truth`` in ``baked``, and falsely closed frames."""
    true_runs, baked_runs = intervals(truth >= threshold), intervals(baked >= threshold)
    onsets, releases, missed = [], [], 0
    for first, last in true_runs:
        match = [(a, b) for a, b in baked_runs if a <= last + 2 and b >= first - 2]
        if not match:
            missed += 1
            continue
        onsets.append(abs(int(match[0][0]) - int(first)))
        releases.append(abs(int(match[-1][1]) - int(last)))
    near = np.zeros(len(truth), bool)
    for first, last in true_runs:
        near[max(0, first - 2):last + 3] = True
    false_closed = int(((baked >= threshold) & ~near).sum())
    return {"closures": len(true_runs), "missed": missed, "onset": onsets, "release": releases,
            "false_closed": false_closed}


def render_blink_video(path: Path, engine: str, size: int, schedule: dict[str, np.ndarray]) -> Path:
    """The default avatar's own blink units rendered frame by frame into an mp4 at ``FPS``."""
    import cv2
    from emotional_avatar.cli.blender_layer import import_blender_module

    studio = import_blender_module("operators.adapters.expression_render").ExpressionStudio(engine, size, samples=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), FPS, (size, size))
    try:
        for i in range(len(schedule["left"])):
            studio.set_units({UNITS[eye]: float(w[i]) for eye, w in schedule.items()})
            writer.write(studio.render()[:, :, ::-1])
    finally:
        writer.release()
        studio.close()
    return path


def bake_blinks(video: Path) -> dict[str, np.ndarray]:
    """The product's bake of ``video`` onto a new default avatar: the baked blink values per eye and frame."""
    from emotional_avatar.animation.patterns import BLINK_KEYS
    from emotional_avatar.cli.blender_layer import import_blender_module

    jobs = import_blender_module("operators.jobs")
    obj = jobs.default_scene(accessories=True)
    report = jobs.bake_onto(obj, video, log=lambda *a: None)
    return {eye: report.channel(BLINK_KEYS[eye]) for eye in UNITS}


def gaze_renders(engine: str, size: int, gazes=GAZES):
    """RGB stills of the default avatar looking straight ahead, then at each (yaw, pitch) of ``gazes``."""
    from emotional_avatar.cli.blender_layer import import_blender_module

    studio = import_blender_module("operators.adapters.expression_render").ExpressionStudio(engine, size, samples=16)
    eyes = [c for c in studio.head.children if c.name.startswith("Avatar Eye")]
    try:
        images = []
        for yaw, pitch in ((0.0, 0.0), *gazes):
            for eye in eyes:
                # the core frame: +Y up, the face along +Z; about +Y turns the gaze to +X (the avatar's left),
                # about +X turns it down
                eye.rotation_mode = 'YXZ'
                eye.rotation_euler = (math.radians(-pitch), math.radians(yaw), 0.0)
            images.append(studio.render())
        return images[0], images[1:]
    finally:
        studio.close()


def track_gazes(straight, images) -> np.ndarray:
    """(n, 2) the tracked gaze (yaw, pitch) of each image relative to the straight-ahead one, degrees: both eyes'
    mean (``landmarks.eyes``: yaw > 0 towards the image's +x, the avatar's own left; pitch > 0 up)."""
    from emotional_avatar.landmarks import FaceTracker
    from emotional_avatar.landmarks.eyes import PITCH, YAW, read_eyes
    from emotional_avatar.landmarks.iris import IrisModel

    tracker, model = FaceTracker(), IrisModel()

    def read(rgb):
        tracker.reset()
        found = tracker.process_image(rgb)
        if not found.face_found:
            return np.full(2, np.nan)
        return read_eyes(model, rgb, found.landmarks)[:, [YAW, PITCH]].mean(axis=0)

    neutral = read(straight)
    return np.array([read(rgb) - neutral for rgb in images])


def main(argv=None) -> int:
    import figures

    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--engine", default="workbench", choices=("workbench", "cycles", "eevee"))
    parser.add_argument("--size", type=int, default=384)
    parser.add_argument("--out", type=Path, default=ROOT / "build" / "eye_roundtrip")
    args = parser.parse_args(argv)
    from emotional_avatar.cli.blender_layer import register_extension

    register_extension()
    schedule = blink_schedule()
    video = render_blink_video(args.out / f"blink_{args.engine}.mp4", args.engine, args.size, schedule)
    baked = bake_blinks(video)
    onset, release, false_closed = [], [], 0
    for eye in UNITS:
        result = compare_blinks(schedule[eye], baked[eye])
        onset += result["onset"]
        release += result["release"]
        false_closed += result["false_closed"]
        print(f"blink, {eye} eye: {result['closures']} closures in the input, {result['missed']} missed; onset error "
              f"{result['onset']} frames, release error {result['release']} frames; {result['false_closed']} "
              f"frames closed where the input is open (2 frames either side of a closure excepted)")
        print("  input: " + "".join("#" if w >= 0.5 else ("+" if w > 0 else ".") for w in schedule[eye]))
        print("  baked: " + "".join("#" if w >= 0.5 else ("+" if w > 0.1 else ".") for w in baked[eye]))
    what = (f"{FRAMES} frames at {FPS} fps of the default avatar's own eyeBlink units rendered in {args.engine} at "
            f"{args.size} px, baked by the product's bake; closed = 0.5")
    figures.value("blink_onset_error_max", max(onset, default=float("nan")), "frames",
                  f"largest onset error over both eyes' closures, {what}")
    figures.value("blink_release_error_max", max(release, default=float("nan")), "frames",
                  f"largest release error, {what}")
    figures.value("blink_false_closed", false_closed, "frames", f"frames baked closed with the input open, {what}")

    straight, images = gaze_renders(args.engine, args.size)
    tracked = track_gazes(straight, images)
    truth = np.array(GAZES)
    error = np.linalg.norm(tracked - truth, axis=1)
    for (yaw, pitch), (ty, tp), e in zip(GAZES, tracked, error):
        print(f"gaze rendered yaw {yaw:+5.1f} pitch {pitch:+5.1f}: tracked yaw {ty:+6.1f} pitch {tp:+6.1f} "
              f"(error {e:4.1f} deg)")
    what = (f"{len(GAZES)} stills of the default avatar, eyeballs turned by known angles (yaw -20..20, pitch "
            f"-10..10), {args.engine} {args.size} px, tracked relative to the straight-ahead still")
    figures.value("gaze_error_median", float(np.nanmedian(error)), "degrees", f"median gaze error, {what}")
    figures.value("gaze_error_max", float(np.nanmax(error)), "degrees", f"largest gaze error, {what}")
    print(f"gaze: median error {np.nanmedian(error):.1f} deg, largest {np.nanmax(error):.1f} deg over {len(GAZES)} "
          f"stills ({int(np.isnan(error).sum())} not tracked)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
