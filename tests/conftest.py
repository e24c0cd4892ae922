"""Shared test fixtures: where the project's shared documents live."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def shared_dir() -> Path:
    """Returns the `shared/` folder (HERMES_SHARED, or `../shared` beside the checkout)."""
    env = os.environ.get("HERMES_SHARED")
    if env:
        return Path(env)
    # beside the checkout (the workspace layout), or the workspace's own copy for clones elsewhere
    for candidate in (REPO.parent / "shared", REPO.parent.parent / "shared", Path("/work/shared")):
        if candidate.is_dir():
            return candidate
    raise FileNotFoundError("set HERMES_SHARED to the shared/ folder (docs/, conformance/)")


@pytest.fixture(scope="session")
def shared() -> Path:
    """The shared documents and conformance traces."""
    return shared_dir()
