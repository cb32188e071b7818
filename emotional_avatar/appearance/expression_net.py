"""face-api.js's FaceExpressionNet without TensorFlow: a face crop in, seven expression probabilities out.

The network (MIT, Vincent Mühler; the weights as shipped in the npm package ``@vladmandic/face-api``)
is a small DenseNet of depthwise-separable convolutions: four dense blocks (32, 64, 128, 256 channels,
each halving the resolution) on a 112x112 RGB crop, a 7x7 average pool and one fully connected layer.
Its weights are 8-bit quantised (``value = q * scale + min``) with float32 biases, described by a
TensorFlow.js weights manifest, so numpy reads them without any deep-learning runtime; OpenCV's DNN
module then runs the convolutions (about 55 MFLOP a face).
"""

from __future__ import annotations

import json
import threading
from pathlib import Path

import cv2
import numpy as np

from ..errors import AvatarError
from . import onnx_writer

#: the network's output order (face-api.js ``FACE_EXPRESSION_LABELS``)
NET_LABELS = ("neutral", "happy", "sad", "angry", "fearful", "disgusted", "surprised")
INPUT_SIZE = 112
MEAN_RGB = np.array([122.782, 117.001, 104.298], np.float32)
BLOCKS = ("dense0", "dense1", "dense2", "dense3")


def read_weights(manifest_path: Path, weights_path: Path) -> dict[str, np.ndarray]:
    """Decode a TensorFlow.js weights manifest and its binary into named float32 arrays."""
    try:
        groups = json.loads(Path(manifest_path).read_text())
        blob = Path(weights_path).read_bytes()
    except (OSError, ValueError) as error:
        raise AvatarError(f"cannot read the expression network: {error}") from error
    weights, offset = {}, 0
    for entry in (w for group in groups for w in group["weights"]):
        shape = tuple(entry["shape"])
        count = int(np.prod(shape))
        quant = entry.get("quantization")
        size = count * (1 if quant else 4)
        if offset + size > len(blob):
            raise AvatarError(f"{weights_path} holds {len(blob)} bytes, the manifest describes more "
                              f"(at least {offset + size}): the file is truncated or not this model")
        if quant:
            if quant["dtype"] != "uint8":
                raise AvatarError(f"unsupported quantisation {quant['dtype']} in {manifest_path}")
            # in float64, rounded once to float32, as TensorFlow.js decodes (JS numbers into a Float32Array):
            # float32 arithmetic would differ by an ulp or more in most of the weights
            raw = np.frombuffer(blob, np.uint8, count, offset)
            values = (raw.astype(np.float64) * quant["scale"] + quant["min"]).astype(np.float32)
            offset += count
        else:
            values = np.frombuffer(blob, "<f4", count, offset).astype(np.float32)
            offset += 4 * count
        weights[entry["name"]] = values.reshape(shape)
    if offset != len(blob):
        raise AvatarError(f"{weights_path} holds {len(blob)} bytes, the manifest describes {offset}")
    return weights


def _graph(weights: dict[str, np.ndarray]) -> bytes:
    """The network as ONNX bytes for ``cv2.dnn``: input (1, 3, 112, 112), output the (1, 256, 1, 1) pool.

    TensorFlow's 'same' padding of a 3x3 kernel is (1, 1) at stride 1 and (0, 1) at stride 2 on these
    even sizes, hence the asymmetric pads; kernels go from TF's (kh, kw, in, out) to ONNX's (out, in, kh, kw).
    """
    nodes, initializers = [], []

    def conv(x, out, kernel, bias=None, stride=1, group=1, pads=None):
        initializers.append(onnx_writer.tensor(out + ":w", kernel))
        inputs = [x, out + ":w"]
        if bias is not None:
            initializers.append(onnx_writer.tensor(out + ":b", bias))
            inputs.append(out + ":b")
        pads = pads if pads is not None else ([1, 1, 1, 1] if stride == 1 else [0, 0, 1, 1])
        nodes.append(onnx_writer.node("Conv", inputs, out, [
            onnx_writer.ints_attribute("kernel_shape", kernel.shape[2:]),
            onnx_writer.ints_attribute("strides", [stride, stride]),
            onnx_writer.ints_attribute("pads", pads), onnx_writer.int_attribute("group", group)]))
        return out

    def separable(x, name, stride):
        depthwise = weights[f"{name}/depthwise_filter"]                     # (3, 3, C, 1)
        x = conv(x, name + ":depthwise", depthwise.transpose(2, 3, 0, 1), stride=stride, group=depthwise.shape[2])
        pointwise = weights[f"{name}/pointwise_filter"]                     # (1, 1, in, out)
        return conv(x, name, pointwise.transpose(3, 2, 0, 1), weights[f"{name}/bias"], pads=[0, 0, 0, 0])

    def op(op_type, inputs, out):
        nodes.append(onnx_writer.node(op_type, inputs, out))
        return out

    x = "input"
    for k, block in enumerate(BLOCKS):
        # a dense block: out1 halves the resolution, out2..out4 each read the ReLU of the sum before them
        if k == 0:
            first = weights[f"{block}/conv0/filters"]
            out1 = conv(x, f"{block}/conv0", first.transpose(3, 2, 0, 1), weights[f"{block}/conv0/bias"], stride=2)
        else:
            out1 = separable(x, f"{block}/conv0", 2)
        out1 = op("Relu", [out1], f"{block}/out1")
        out2 = separable(out1, f"{block}/conv1", 1)
        sum2 = op("Add", [out1, out2], f"{block}/sum2")
        out3 = separable(op("Relu", [sum2], f"{block}/in3"), f"{block}/conv2", 1)
        sum3 = op("Add", [sum2, out3], f"{block}/sum3")
        out4 = separable(op("Relu", [sum3], f"{block}/in4"), f"{block}/conv3", 1)
        x = op("Relu", [op("Add", [sum3, out4], f"{block}/sum4")], f"{block}/out")
    op("GlobalAveragePool", [x], "embedding")          # the 7x7 'valid' average pool of the 7x7 map
    return onnx_writer.model(nodes, initializers, "input", (1, 3, INPUT_SIZE, INPUT_SIZE),
                             "embedding", (1, 256, 1, 1), name="face_expression_net")


class ExpressionNet:
    """The expression network with its weights loaded once; ``__call__`` runs one 112x112 RGB crop.

    The convolutions run in OpenCV's DNN module (2.4 ms a face on one core; a numpy version took 5-7 ms),
    from a graph written in memory (``_graph``); a lock keeps one forward pass at a time, since a
    ``cv2.dnn`` net holds its input and output between calls and instances are shared per process.
    """

    def __init__(self, weights: dict[str, np.ndarray]):
        missing = [f"{b}/conv{i}" for b in BLOCKS for i in range(4)
                   if not any(k.startswith(f"{b}/conv{i}/") for k in weights)]
        if missing or "fc/weights" not in weights:
            raise AvatarError(f"expression network weights incomplete (missing {missing or ['fc']})")
        self.weights = weights
        try:
            self._dnn = cv2.dnn.readNetFromONNX(np.frombuffer(_graph(weights), np.uint8))
        except (cv2.error, KeyError, ValueError) as error:
            raise AvatarError(f"the expression network could not be built: {error}") from error
        self._lock = threading.Lock()

    @classmethod
    def from_files(cls, manifest_path: Path, weights_path: Path) -> "ExpressionNet":
        return cls(read_weights(manifest_path, weights_path))

    def embedding(self, crop: np.ndarray) -> np.ndarray:
        """The 256 pooled features of one (112, 112, 3) uint8 RGB crop."""
        if crop.shape != (INPUT_SIZE, INPUT_SIZE, 3):
            raise ValueError(f"expected a ({INPUT_SIZE}, {INPUT_SIZE}, 3) crop, got {crop.shape}")
        planes = ((crop.astype(np.float32) - MEAN_RGB) / np.float32(255.0)).transpose(2, 0, 1)[None]
        with self._lock:
            self._dnn.setInput(np.ascontiguousarray(planes))
            return self._dnn.forward().reshape(-1).copy()

    def probabilities_from_embedding(self, embedding: np.ndarray) -> np.ndarray:
        """Softmax of the fully connected layer, in ``NET_LABELS`` order."""
        z = embedding @ self.weights["fc/weights"] + self.weights["fc/bias"]
        z = np.exp(z - z.max())
        return z / z.sum()

    def __call__(self, crop: np.ndarray) -> np.ndarray:
        """Softmax probabilities of one crop, in ``NET_LABELS`` order."""
        return self.probabilities_from_embedding(self.embedding(crop))
