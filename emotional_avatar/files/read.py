"""Reading the project's JSON files with bounds: a size limit, no deep nesting, no NaN/Infinity literals.

Loaders validate each field after this; here the file itself is checked, so that a huge, truncated or
maliciously nested file is one ``InvalidInputError`` line rather than a ``MemoryError`` or ``RecursionError``.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np

from ..errors import InvalidInputError

MAX_JSON_BYTES = 256 * 1024 * 1024      # a calibration of 5 x 300 frames is ~1 MB; sets ~1 MB
MAX_DEPTH = 64                          # the project's documents nest 5 levels at most


def _no_constant(name: str):
    raise ValueError(f"{name} is not a number JSON allows")


def parse_json(text: str, what: str, max_depth: int = MAX_DEPTH):
    """Parse ``text``; ``NaN``/``Infinity`` literals and nesting deeper than ``max_depth`` are refused."""
    depth = _depth(text)
    if depth > max_depth:
        raise InvalidInputError(f"{what} nests {depth} levels deep (at most {max_depth})")
    try:
        return json.loads(text, parse_constant=_no_constant)
    except (ValueError, RecursionError) as exc:
        raise InvalidInputError(f"cannot read {what}: not valid JSON ({str(exc).splitlines()[0]})") from None


def read_json(path: str | os.PathLike, what: str, max_bytes: int = MAX_JSON_BYTES, max_depth: int = MAX_DEPTH):
    """The parsed JSON of ``path`` (``what`` names it in messages), checked as ``parse_json`` does and
    no larger than ``max_bytes``."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if not path.is_file():
            raise InvalidInputError(f"{what} {path} is not a file")
        if size > max_bytes:
            raise InvalidInputError(f"{what} {path} is {size / 1e6:.0f} MB, more than the "
                                    f"{max_bytes / 1e6:.0f} MB allowed")
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InvalidInputError(f"{what} not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"cannot read {what} {path}: {exc}") from None
    return parse_json(text, f"{what} {path}", max_depth)


_STRING = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)


def _depth(text: str) -> int:
    """Deepest bracket nesting of JSON text, strings skipped (vectorised, no recursion)."""
    codes = np.frombuffer(_STRING.sub("", text).encode("utf-8"), dtype=np.uint8)
    step = ((codes == ord("[")) | (codes == ord("{"))).astype(np.int32)
    step -= (codes == ord("]")) | (codes == ord("}"))
    return int(np.cumsum(step).max(initial=0))
