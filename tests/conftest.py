"""Shared fixtures. Test data comes from ../shared/data (see its README); a missing folder fails
loudly instead of skipping, so CI can never pass on an empty run."""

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


@pytest.fixture(scope="session")
def makehuman_dir() -> Path:
    return shared("meshes", "makehuman")


@pytest.fixture(scope="session")
def base_mesh(makehuman_dir):
    from emotional_avatar.mesh import read_obj

    return read_obj(makehuman_dir / "base" / "base.obj")
