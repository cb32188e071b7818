"""Where the tests find the checkout and ../shared/data. Missing data fails loudly, never skips."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SHARED_DATA = Path(os.environ.get("EMOTIONAL_AVATAR_SHARED", ROOT.parent / "shared")) / "data"


def shared(*parts: str) -> Path:
    """Path inside ../shared/data; fails the test (not skips) when it is missing."""
    path = SHARED_DATA.joinpath(*parts)
    if not path.exists():
        pytest.fail(f"test data missing: {path} (CI lays ../shared beside the clone)", pytrace=False)
    return path
