"""The per-robot state arrays of a simulator, allocated for new robots in one block."""

from __future__ import annotations

import numpy as np

from sim import sensors
from sim.simulator_config import SimConfig

BEACON_PHASE_STRIDE = 7  # spreads the robots' beacon scans over the ticks


def robot_arrays(first: int, poses: np.ndarray, config: SimConfig) -> dict[str, np.ndarray]:
    """Fresh state for robots first, first + 1, ...: name -> array with one row per robot."""
    n, sc, tick_us = len(poses), config.sensors, config.tick_us
    index = np.arange(first, first + n)
    return {
        "poses": np.asarray(poses, dtype=np.float64).reshape(-1, 3),
        "cmd": np.zeros((n, 2)),  # [m/s, rad/s] after clamping
        "cmd_until": np.zeros(n, dtype=np.int64),  # the tick at which the command lapses
        "docked": np.zeros(n, dtype=bool),
        "bumper": np.zeros(n, dtype=bool),
        "contact": np.zeros(n, dtype=bool),  # something within the bumper's reach, any side
        "touching": np.zeros(n, dtype=bool),  # has hit something and is still against it
        "collisions": np.zeros(n, dtype=np.int64),
        "distance_m": np.zeros(n),
        "ir_dock": np.full(n, -1),
        "lidar": np.full((n, sc.lidar_beams), np.inf),
        "lidar_stamp_s": np.full(n, -1.0),
        "lidar_phase": index % sensors.period_ticks(sc.lidar_rate_hz, tick_us),
        "beacon_phase": (index * BEACON_PHASE_STRIDE)
        % sensors.period_ticks(sc.beacon_rate_hz, tick_us),
    }
