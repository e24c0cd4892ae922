"""Scripted controllers for headless runs: a right-wall follower over the whole fleet at once."""

from __future__ import annotations

import math

import numpy as np

from sim.simulator import Simulator

SETPOINT_M = 0.5  # [m] from the robot's centre to its right-hand wall
CRUISE_MPS = 0.3


class WallFollower:
    """Keeps every robot at `SETPOINT_M` from its right wall; backs off and turns left on a bump.

    It reads each robot's latest LiDAR sweep and bumper, and commands at 10 Hz, like the agent.
    """

    def __init__(self, sim: Simulator) -> None:
        angles = np.degrees(sim.angles)
        self.right = (angles >= -120) & (angles <= -30)
        self.front = (angles >= -25) & (angles <= 25)
        self.right_angles = sim.angles[self.right]
        self.recover = np.zeros(sim.robot_count, dtype=np.int64)  # controller periods left
        self.period_ticks = max(1, round(100_000 / sim.config.tick_us))

    def __call__(self, sim: Simulator) -> None:
        """Sends every robot its next command (every 0.1 s of sim time)."""
        if sim.tick % self.period_ticks:
            return
        v, w = self.follow(np.minimum(sim.lidar, 12.0))
        self.recover[sim.bumper & (self.recover == 0)] = 15
        backing, turning = self.recover > 8, (self.recover > 0) & (self.recover <= 8)
        v[backing], w[backing] = -0.2, 0.0
        v[turning], w[turning] = 0.0, 1.0
        self.recover = np.maximum(self.recover - 1, 0)
        sim.set_commands(v, w)

    def follow(self, ranges_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Commands from LiDAR ranges (N, 360): hold the right wall, turn left before a wall."""
        right = ranges_m[:, self.right]
        nearest = right.argmin(axis=1)
        distance = right[np.arange(len(right)), nearest]
        wall_angle = self.right_angles[nearest] + math.pi / 2  # > 0: heading into the wall
        w = np.clip(1.5 * wall_angle - 2.0 * (distance - SETPOINT_M), -1.2, 1.2)
        v = np.full(len(ranges_m), CRUISE_MPS)
        blocked = ranges_m[:, self.front].min(axis=1) < 0.7
        v[blocked], w[blocked] = 0.05, 1.2
        lost = distance > 3.0
        w[lost & ~blocked] = -0.8
        return v, w
