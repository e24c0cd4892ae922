"""One simulated robot as a robot client sees it: commands in, sensor readings out.

The interface mirrors the Create 3's: `cmd_vel(linear, angular)`, the `dock` and `undock`
actions, and readings of the LiDAR, the bumper, the dock's IR field and the beacons.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from sim.docking import ActionStatus

if TYPE_CHECKING:
    from sim.simulator import Simulator


class Pose(NamedTuple):
    """A ground-truth pose: metres east and north, heading in radians (0 = east, CCW)."""

    x_m: float
    y_m: float
    theta_rad: float


class BeaconSample(NamedTuple):
    """One beacon advertisement heard: which beacon, its RSSI and when (sim time)."""

    beacon: str
    rssi_dbm: float
    stamp_s: float


@dataclass(frozen=True)
class LidarScan:
    """The latest LiDAR sweep: ranges per beam (inf = no return), beam i at angle_min + i*inc."""

    stamp_s: float
    angle_min_rad: float
    angle_increment_rad: float
    ranges_m: np.ndarray


@dataclass(frozen=True)
class Readings:
    """Everything a robot senses at one moment, plus its ground-truth pose for logging."""

    stamp_s: float
    lidar: LidarScan | None  # None until the first sweep
    bumper_pressed: bool
    dock_visible: bool
    beacons: list[BeaconSample]  # every sample heard since the previous read
    docked: bool
    action: ActionStatus | None  # the last dock/undock action
    pose: Pose


class RobotHandle:
    """Drives robot `index` of a simulator the way a client drives a real Create 3."""

    def __init__(self, sim: Simulator, index: int) -> None:
        self.sim, self.index = sim, index

    def cmd_vel(self, linear_mps: float, angular_rps: float) -> None:
        """Sets the velocity (clamped to the body's limits) for the next 0.5 s."""
        self.sim.cmd_vel(self.index, linear_mps, angular_rps)

    def dock(self) -> ActionStatus:
        """Starts the dock action; its status shows in `read().action` until it ends."""
        return self.sim.start_dock(self.index)

    def undock(self) -> ActionStatus:
        """Starts the undock action (backs out of the dock)."""
        return self.sim.start_undock(self.index)

    def read(self) -> Readings:
        """The current readings; beacon samples are handed over once."""
        return self.sim.readings(self.index)

    @property
    def pose(self) -> Pose:
        """The ground-truth pose."""
        x, y, theta = self.sim.poses[self.index]
        return Pose(float(x), float(y), float(theta))
