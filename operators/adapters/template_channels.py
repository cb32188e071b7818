"""The templates' mix factors on an avatar's materials, for live mode's per-frame writes and a bake's keys."""

from __future__ import annotations

import json

import numpy as np
import bpy

from ...emotional_avatar.animation import EXPRESSIONS
from ...emotional_avatar.animation.patterns import expression_key
from .keyframes import write_keys
from .template_graph import INPUTS, NODE_NAME, PROP


class TemplateChannels:
    """The template weight inputs of an avatar's materials, for per-frame writes and keyframes."""

    def __init__(self, obj: bpy.types.Object):
        self.targets = []                      # (node tree, group node)
        for mat in obj.data.materials if obj.type == 'MESH' else []:
            if mat is not None and PROP in mat and mat.node_tree is not None:
                node = mat.node_tree.nodes.get(json.loads(mat[PROP]).get("node", NODE_NAME))
                if node is not None:
                    self.targets.append((mat.node_tree, node))

    def __bool__(self) -> bool:
        return bool(self.targets)

    def set(self, values: dict) -> None:
        """Set each emotion's factor from a DriveFrame's ``values`` ("EA happy", ...), clipped to 0..1."""
        for _, node in self.targets:
            for emotion in EXPRESSIONS:
                value = values.get(expression_key(emotion))
                if value is not None:
                    node.inputs[INPUTS[emotion]].default_value = min(max(float(value), 0.0), 1.0)

    def channels(self) -> list[tuple]:
        """(node tree, data path, -1) of every factor, in ``values()`` order (for live-mode drivers)."""
        return [(tree, f'nodes["{node.name}"].inputs[{node.inputs.find(INPUTS[emotion])}].default_value', -1)
                for tree, node in self.targets for emotion in EXPRESSIONS]

    def values(self) -> list[float]:
        """Every factor now, in ``channels()`` order."""
        return [float(node.inputs[INPUTS[emotion]].default_value) for _, node in self.targets for emotion in EXPRESSIONS]

    def set_values(self, values) -> None:
        """Set every factor, in ``channels()`` order."""
        pairs = [(node, emotion) for _, node in self.targets for emotion in EXPRESSIONS]
        for (node, emotion), value in zip(pairs, values):
            node.inputs[INPUTS[emotion]].default_value = value

    def mix(self, values: dict) -> list[float]:
        """``values()`` as ``set(values)`` would leave them: each emotion's key value clipped to 0..1."""
        now = self.values()
        out = []
        for k, emotion in enumerate(EXPRESSIONS * len(self.targets)):
            value = values.get(expression_key(emotion))
            out.append(now[k] if value is None else min(max(float(value), 0.0), 1.0))
        return out

    def write_keys(self, frames: np.ndarray, channels: dict) -> None:
        """Keyframe the factors: ``channels`` maps "EA happy" ... to per-frame values."""
        for tree, node in self.targets:
            for emotion in EXPRESSIONS:
                values = channels.get(expression_key(emotion))
                if values is None:
                    continue
                index = next(i for i, s in enumerate(node.inputs) if s.name == INPUTS[emotion])
                write_keys(tree, f'nodes["{node.name}"].inputs[{index}].default_value', frames,
                           np.clip(np.asarray(values, np.float64), 0.0, 1.0))
