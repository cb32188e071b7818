"""A contact sheet of baked frames beside the video frames they came from (one PNG), rendered headless."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...emotional_avatar.errors import OutputError
from ...emotional_avatar.expression.sheet import contact_sheet
from ...emotional_avatar.files import write_bytes
from .preview import render_png


def _video_frames(video: Path, indices) -> dict[int, np.ndarray]:
    import cv2

    capture, frames, wanted = cv2.VideoCapture(str(video)), {}, set(indices)
    index = 0
    while wanted - frames.keys():
        ok, bgr = capture.read()
        if not ok:
            break
        if index in wanted:
            frames[index] = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        index += 1
    capture.release()
    return frames


def render_contact_sheet(scene, head, video: Path, report, path: Path, count: int = 8, size: int = 240,
                         progress=None) -> Path:
    """Render ``count`` baked frames beside the video frames they came from, in one PNG.

    ``progress(done, total)`` follows each rendered tile."""
    import cv2

    old = (scene.render.resolution_x, scene.render.resolution_y, scene.render.filepath)
    scene.render.resolution_x = scene.render.resolution_y = size
    picks = np.linspace(0, report.frames - 1, count).round().astype(int)
    frames = _video_frames(video, picks)
    fps = scene.render.fps / scene.render.fps_base
    tiles = []
    for index in picks:
        scene.frame_set(int(round(scene.frame_start + report.times[index] * fps)))
        tile_path = path.parent / f".sheet_{index}.png"
        render_png(scene, str(tile_path))
        avatar = cv2.cvtColor(cv2.imread(str(tile_path)), cv2.COLOR_BGR2RGB)
        tile_path.unlink()
        source = frames.get(index, np.zeros((size, size, 3), np.uint8))
        source = cv2.resize(source, (int(source.shape[1] * size / source.shape[0]), size))
        tile = np.hstack([source, avatar])
        caption = f"{report.times[index]:.1f}s {report.label_per_frame[index] or 'no face'}"
        cv2.putText(tile, caption, (8, size - 12), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 3)
        cv2.putText(tile, caption, (8, size - 12), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 0), 1)
        tiles.append(tile)
        if progress is not None:
            progress(len(tiles), len(picks))
    sheet = contact_sheet(tiles, columns=2, tile_width=tiles[0].shape[1])
    ok, encoded = cv2.imencode(path.suffix or ".png", cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))
    if not ok:
        raise OutputError(f"{path}: OpenCV could not encode the contact sheet")
    write_bytes(path, encoded.tobytes(), what="contact sheet")
    scene.render.resolution_x, scene.render.resolution_y, scene.render.filepath = old
    return path
