"""Shared fixtures. Test data comes from ../shared/data (see its README) through ``testdata.shared``."""

from __future__ import annotations

from pathlib import Path

import pytest

from testdata import ROOT, SHARED_DATA, shared  # noqa: F401  (re-exported for older imports)


@pytest.fixture(scope="session")
def makehuman_dir() -> Path:
    return shared("meshes", "makehuman")


@pytest.fixture(scope="session")
def base_mesh(makehuman_dir):
    from emotional_avatar.mesh import read_obj

    return read_obj(makehuman_dir / "base" / "base.obj")
