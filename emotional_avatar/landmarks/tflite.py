"""Loading a TFLite network through OpenCV and naming its outputs by shape."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InvalidInputError


def load_tflite(path: Path):
    """Read a TFLite file with ``cv2.dnn.readNetFromTFLite``; unreadable files raise InvalidInputError."""
    import cv2

    try:
        net = cv2.dnn.readNetFromTFLite(str(path))
    except cv2.error as exc:
        raise InvalidInputError(f"cannot read model {path.name}: {str(exc).strip().splitlines()[-1]}") from exc
    if net.empty():
        raise InvalidInputError(f"cannot read model {path.name}: OpenCV returned an empty network")
    return net


def outputs_by_size(net, blob: np.ndarray, sizes: dict[str, int],
                    names: tuple[str, ...] | None = None) -> dict[str, np.ndarray]:
    """Run ``net`` on ``blob`` and return its outputs keyed by name from ``sizes`` (name -> element count).

    OpenCV 4.11 and 5.x list the outputs in different orders, so each output is identified by
    how many values it holds (e.g. 896*16 regressors vs 896 scores), never by position.
    ``names``: the net's ``getUnconnectedOutLayersNames()``, if the caller keeps them (None: asked here).
    """
    net.setInput(blob)
    raw = net.forward(names or net.getUnconnectedOutLayersNames())
    by_size = {int(np.prod(out.shape)): out for out in raw}
    missing = [name for name, size in sizes.items() if size not in by_size]
    if missing:
        shapes = [tuple(out.shape) for out in raw]
        raise InvalidInputError(f"model outputs {shapes} do not match the expected sizes for {missing}")
    return {name: by_size[size] for name, size in sizes.items()}
