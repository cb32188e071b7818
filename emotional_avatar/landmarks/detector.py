"""BlazeFace short-range face detector (128x128 input, 896 anchors) run by OpenCV's TFLite importer."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..assets.paths import model_path
from .tflite import load_tflite, outputs_by_size

INPUT_SIZE = 128
#: (stride, anchors per cell) of the short-range model: 16x16x2 at stride 8, then 8x8x6 at stride 16
ANCHOR_LAYERS = ((8, 2), (16, 6))
N_ANCHORS = 896
#: keypoint order in the model output (image left/right as seen in a non-mirrored photo)
KEYPOINTS = ("right_eye", "left_eye", "nose_tip", "mouth", "right_ear", "left_ear")


@dataclass(frozen=True)
class Detection:
    """One detected face, in image pixels.

    box (4,) float64: x0, y0, x1, y1; keypoints (6, 2) float64 in ``KEYPOINTS`` order; score in [0, 1].
    """

    box: np.ndarray
    keypoints: np.ndarray
    score: float

    @property
    def area(self) -> float:
        return float(max(self.box[2] - self.box[0], 0) * max(self.box[3] - self.box[1], 0))

    @property
    def center(self) -> np.ndarray:
        return np.array([(self.box[0] + self.box[2]) / 2, (self.box[1] + self.box[3]) / 2])


def make_anchors() -> np.ndarray:
    """Anchor centres (896, 2) in [0, 1], in the model's output order (row, column, anchor)."""
    centres = []
    for stride, per_cell in ANCHOR_LAYERS:
        n = INPUT_SIZE // stride
        ys, xs = np.mgrid[0:n, 0:n]
        cell = np.stack([(xs + 0.5) / n, (ys + 0.5) / n], axis=-1).reshape(-1, 1, 2)
        centres.append(np.repeat(cell, per_cell, axis=1).reshape(-1, 2))
    anchors = np.concatenate(centres)
    assert anchors.shape == (N_ANCHORS, 2)
    return anchors


def iou(box: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Intersection over union of one box (4,) against boxes (n, 4)."""
    x0 = np.maximum(box[0], boxes[:, 0])
    y0 = np.maximum(box[1], boxes[:, 1])
    x1 = np.minimum(box[2], boxes[:, 2])
    y1 = np.minimum(box[3], boxes[:, 3])
    inter = np.clip(x1 - x0, 0, None) * np.clip(y1 - y0, 0, None)
    area = (box[2] - box[0]) * (box[3] - box[1])
    areas = (boxes[:, 2] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 1])
    return inter / np.maximum(area + areas - inter, 1e-12)


def weighted_nms(boxes: np.ndarray, keypoints: np.ndarray, scores: np.ndarray, threshold: float):
    """MediaPipe's weighted non-maximum suppression: overlapping candidates are averaged by score.

    Averaging (rather than keeping the single best) steadies the box from frame to frame.
    Returns a list of (box (4,), keypoints (6, 2), score).
    """
    order = np.argsort(-scores)
    boxes, keypoints, scores = boxes[order], keypoints[order], scores[order]
    remaining = np.ones(len(scores), bool)
    kept = []
    for i in range(len(scores)):
        if not remaining[i]:
            continue
        group = remaining & (iou(boxes[i], boxes) > threshold)
        remaining &= ~group
        w = scores[group] / scores[group].sum()
        kept.append((w @ boxes[group], np.tensordot(w, keypoints[group], axes=1), float(scores[i])))
    return kept


class FaceDetector:
    """BlazeFace short range. Set up once; ``detect(rgb)`` per frame.

    Parameters
    ----------
    score_threshold : minimum sigmoid score of a candidate (MediaPipe uses 0.5).
    nms_threshold : IoU above which candidates merge (MediaPipe uses 0.3).
    """

    def __init__(self, score_threshold: float = 0.5, nms_threshold: float = 0.3, path=None):
        self.score_threshold = score_threshold
        self.nms_threshold = nms_threshold
        self.net = load_tflite(path or model_path("face_detector"))
        self._outputs = self.net.getUnconnectedOutLayersNames()
        self.anchors = make_anchors()

    def _letterbox(self, rgb: np.ndarray):
        """Pad to a square (keeping the aspect ratio, as the model was trained) and scale to 128x128."""
        import cv2

        h, w = rgb.shape[:2]
        side = max(h, w)
        pad_x, pad_y = (side - w) // 2, (side - h) // 2
        square = cv2.copyMakeBorder(rgb, pad_y, side - h - pad_y, pad_x, side - w - pad_x, cv2.BORDER_CONSTANT)
        small = cv2.resize(square, (INPUT_SIZE, INPUT_SIZE), interpolation=cv2.INTER_AREA)
        blob = small.astype(np.float32).transpose(2, 0, 1)[None] * (2.0 / 255.0) - 1.0   # [-1, 1], NCHW
        return blob, side, pad_x, pad_y

    def detect(self, rgb: np.ndarray) -> list[Detection]:
        """Faces in an RGB uint8 image (h, w, 3), best score first."""
        blob, side, pad_x, pad_y = self._letterbox(rgb)
        out = outputs_by_size(self.net, blob, {"scores": N_ANCHORS, "boxes": N_ANCHORS * 16}, self._outputs)
        raw = out["boxes"].reshape(N_ANCHORS, 16)
        logits = out["scores"].reshape(N_ANCHORS).astype(np.float64)
        scores = 1.0 / (1.0 + np.exp(-np.clip(logits, -100, 100)))
        keep = scores >= self.score_threshold
        if not keep.any():
            return []
        raw, scores, anchors = raw[keep].astype(np.float64), scores[keep].astype(np.float64), self.anchors[keep]
        centre = raw[:, :2] / INPUT_SIZE + anchors
        half = raw[:, 2:4] / INPUT_SIZE / 2
        boxes = np.concatenate([centre - half, centre + half], axis=1)
        keypoints = raw[:, 4:].reshape(-1, 6, 2) / INPUT_SIZE + anchors[:, None, :]
        detections = []
        for box, kps, score in weighted_nms(boxes, keypoints, scores, self.nms_threshold):
            # from the padded unit square back to image pixels
            box_px = box * side - np.array([pad_x, pad_y, pad_x, pad_y])
            kps_px = kps * side - np.array([pad_x, pad_y])
            detections.append(Detection(box_px, kps_px, score))
        return detections

    def detect_tiled(self, rgb: np.ndarray, tile: int) -> list[Detection]:
        """Faces too small for the whole-image pass: detect on overlapping square tiles of ``tile`` pixels
        (stride tile/2) and merge the results. Costs one pass per tile, so callers use it only as a fallback.
        """
        h, w = rgb.shape[:2]
        stride = max(tile // 2, 1)
        found = []
        for y in range(0, max(h - tile, 0) + 1, stride):
            for x in range(0, max(w - tile, 0) + 1, stride):
                offset = np.array([x, y], dtype=np.float64)
                for d in self.detect(np.ascontiguousarray(rgb[y:y + tile, x:x + tile])):
                    found.append(Detection(d.box + np.tile(offset, 2), d.keypoints + offset, d.score))
        if not found:
            return []
        merged = weighted_nms(np.array([d.box for d in found]), np.array([d.keypoints for d in found]),
                              np.array([d.score for d in found]), self.nms_threshold)
        return [Detection(box, kps, score) for box, kps, score in merged]
