"""Shared worlds for the simulator tests (built once; numba compiles once per session)."""

from __future__ import annotations

import numpy as np
import pytest

from sim.tunnel_map import load_map, shipped_map_path
from sim.world import World, build_world


@pytest.fixture(scope="session")
def maze_world() -> World:
    """The test maze: I1 at the origin, 10 m tunnels, 3 m wide."""
    return build_world(load_map(shipped_map_path("test-maze")))


@pytest.fixture(scope="session")
def campus_world() -> World:
    """The Carleton campus map."""
    return build_world(load_map(shipped_map_path("carleton")))


@pytest.fixture
def rng() -> np.random.Generator:
    """A seeded generator for noise draws."""
    return np.random.default_rng(1234)
