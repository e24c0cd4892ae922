"""The simulator: a fixed-step clock in integer ticks, moving and sensing a fleet of robots.

Each step decides (commands, manoeuvres) -> integrates (exact arcs) -> collides -> senses.
Every robot draws its noise from its own generator, spawned from the seed, so a robot's noise
does not depend on how many others share the world.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from sim import sensors
from sim.body import clamp_command, diff_drive
from sim.collide import clearances, resolve_collisions
from sim.docking import ActionStatus, DockManoeuvre, UndockManoeuvre
from sim.fleet_state import robot_arrays
from sim.raycast import cast_scans
from sim.robot import BeaconSample, LidarScan, Pose, Readings, RobotHandle
from sim.simulator_config import SimConfig
from sim.world import World

BUMPER_CONTACT_M = 0.01  # [m] the bumper reads pressed while something is this close in front


class Simulator:
    """A world and its robots, advanced one tick at a time by `step()`."""

    def __init__(self, world: World, poses, seed: int, config: SimConfig | None = None) -> None:
        self.world, self.config = world, config or SimConfig()
        self.tick = 0
        self.angles = sensors.beam_angles_rad(self.config.sensors)
        self._seeds = np.random.SeedSequence(seed)
        self.rngs: list[np.random.Generator] = []
        self.heard: list[list[BeaconSample]] = []
        self.actions: list[ActionStatus | None] = []
        self.manoeuvres: dict[int, DockManoeuvre | UndockManoeuvre] = {}
        dock_rows = [(*d.emitter_xy, *d.axis_out) for d in world.docks]
        self._dock_rows = np.array(dock_rows, dtype=np.float64).reshape(-1, 4)
        self._grow(np.asarray(poses, dtype=np.float64).reshape(-1, 3))

    def _grow(self, poses: np.ndarray) -> None:
        first = len(self.rngs)
        for name, block in robot_arrays(first, poses, self.config).items():
            setattr(self, name, np.concatenate([getattr(self, name), block]) if first else block)
        self.rngs += [np.random.default_rng(s) for s in self._seeds.spawn(len(poses))]
        self.heard += [[] for _ in range(len(poses))]
        self.actions += [None] * len(poses)

    def add_robot(self, pose) -> int:
        """Adds a robot at `pose` (x, y, theta) and returns its index.

        Its noise stream is the one it would have had had it been there from the start.
        """
        self._grow(np.asarray(pose, dtype=np.float64).reshape(1, 3))
        return len(self.rngs) - 1

    @property
    def now_s(self) -> float:
        """Simulated time in seconds."""
        return self.tick * self.config.tick_us / 1_000_000

    @property
    def robot_count(self) -> int:
        """How many robots share the world."""
        return len(self.poses)

    def robot(self, index: int) -> RobotHandle:
        """A handle to drive robot `index` like a Create 3."""
        return RobotHandle(self, index)

    def cmd_vel(self, index: int, linear_mps: float, angular_rps: float) -> None:
        """Commands one robot's velocity for `cmd_timeout_s` (ignored while docked or docking)."""
        self.set_commands(np.array([linear_mps]), np.array([angular_rps]), np.array([index]))

    def set_commands(self, linear_mps, angular_rps, which=None) -> None:
        """Commands many robots at once (all, or the indices in `which`)."""
        which = np.arange(self.robot_count) if which is None else np.asarray(which)
        v, w = clamp_command(self.config.body, linear_mps, angular_rps)
        self.cmd[which, 0], self.cmd[which, 1] = v, w
        timeout_ticks = round(self.config.body.cmd_timeout_s * 1e6 / self.config.tick_us)
        self.cmd_until[which] = self.tick + timeout_ticks

    def start_dock(self, index: int) -> ActionStatus:
        """Starts docking; fails at once unless the robot is in a dock's IR field."""
        self.ir_dock[index] = sensors.ir_visible(self.poses[index : index + 1], self._dock_rows,
                                                 self.config.sensors)[0]
        if self.docked[index]:
            status = ActionStatus("dock", "succeeded", "already docked")
        elif self.ir_dock[index] < 0:
            status = ActionStatus("dock", "failed", "no dock in view (IR field not seen)")
        else:
            self.manoeuvres[index] = DockManoeuvre(self.world.docks[self.ir_dock[index]])
            status = self.manoeuvres[index].status
        self.actions[index] = status
        return status

    def start_undock(self, index: int) -> ActionStatus:
        """Starts backing out of the dock; fails unless docked."""
        if not self.docked[index]:
            status = ActionStatus("undock", "failed", "not docked")
        else:
            self.docked[index] = False
            self.manoeuvres[index] = UndockManoeuvre()
            status = self.manoeuvres[index].status
        self.actions[index] = status
        return status

    def step(self) -> None:
        """Advances the world by one tick: decide, integrate, collide, sense."""
        v, w = self._decide()
        old = self.poses
        moved = diff_drive(old, v, w, self.config.dt_s)
        self.poses, hit = resolve_collisions(self.world, old, moved, self.config.body.radius_m)
        self.collisions += hit & ~self.touching
        self.distance_m += np.where(hit, 0.0, np.abs(v) * self.config.dt_s)
        self.cmd_until[hit] = self.tick
        self.tick += 1
        self._end_blocked_manoeuvres(hit)
        self._sense(hit)

    def _decide(self) -> tuple[np.ndarray, np.ndarray]:
        live = self.cmd_until > self.tick
        v = np.where(live & ~self.docked, self.cmd[:, 0], 0.0)
        w = np.where(live & ~self.docked, self.cmd[:, 1], 0.0)
        for index, manoeuvre in list(self.manoeuvres.items()):
            seen = self.ir_dock[index]
            in_view = seen >= 0 and self.world.docks[seen] == getattr(manoeuvre, "dock", None)
            v[index], w[index] = manoeuvre.command(self.poses[index], self.config.dt_s, in_view)
            self._settle(index, manoeuvre)
        return clamp_command(self.config.body, v, w)

    def _settle(self, index: int, manoeuvre) -> None:
        self.actions[index] = manoeuvre.status
        if manoeuvre.status.state == "running":
            return
        del self.manoeuvres[index]
        self.cmd_until[index] = self.tick
        if manoeuvre.status.name == "dock" and manoeuvre.status.state == "succeeded":
            self.docked[index] = True

    def _end_blocked_manoeuvres(self, hit: np.ndarray) -> None:
        for index in [i for i in self.manoeuvres if hit[i]]:
            name = self.manoeuvres.pop(index).status.name
            self.actions[index] = ActionStatus(name, "failed", "blocked: the robot hit something")

    def _sense(self, hit: np.ndarray) -> None:
        clear, bearing = clearances(self.world, self.poses, self.config.body.radius_m)
        self.contact = clear < BUMPER_CONTACT_M
        self.touching = hit | (self.touching & self.contact)
        self.bumper = self.contact & (np.abs(bearing) <= math.pi / 2)  # the bumper is in front
        self.ir_dock = sensors.ir_visible(self.poses, self._dock_rows, self.config.sensors)
        self._sense_lidar()
        self._sense_beacons()

    def _sense_lidar(self) -> None:
        sc = self.config.sensors
        due = np.flatnonzero(sensors.due(self.tick, sc.lidar_rate_hz, self.config.tick_us,
                                         self.lidar_phase))
        if len(due) == 0:
            return
        true_m = cast_scans(self.world, self.poses, self.angles, sc.lidar_max_m,
                            self.config.body.radius_m, backend=self.config.backend, which=due)
        draws = sensors.draw_lidar_noise(self.rngs, due, sc.lidar_beams)
        self.lidar[due] = sensors.apply_lidar_noise(true_m, draws, sc)
        self.lidar_stamp_s[due] = self.now_s

    def _sense_beacons(self) -> None:
        sc = self.config.sensors
        due = np.flatnonzero(sensors.due(self.tick, sc.beacon_rate_hz, self.config.tick_us,
                                         self.beacon_phase))
        if len(due) == 0:
            return
        distances = sensors.beacon_distances_m(self.poses[due], self.world.beacons, sc)
        names, now = self.world.beacon_names, self.now_s
        for row, index in enumerate(due):
            walls = self._walls_to_beacons(index)
            heard, rssi = sensors.rssi_samples(distances[row], walls, sc, self.rngs[index])
            self.heard[index].extend(
                BeaconSample(names[k], float(r), now) for k, r in zip(heard, rssi, strict=True))

    def _walls_to_beacons(self, index: int) -> np.ndarray:
        if self.config.sensors.wall_attenuation_db == 0.0:
            return np.zeros(len(self.world.beacons))
        x, y = self.poses[index, 0], self.poses[index, 1]
        walls = self.world.segments[: self.world.wall_count]
        return sensors.walls_between(x, y, self.world.beacons, walls)

    def readings(self, index: int) -> Readings:
        """Robot `index`'s readings now; its beacon samples are handed over and cleared."""
        heard, self.heard[index] = self.heard[index], []
        scan = None
        if self.lidar_stamp_s[index] >= 0:
            scan = LidarScan(float(self.lidar_stamp_s[index]), float(self.angles[0]),
                             float(self.angles[1] - self.angles[0]), self.lidar[index].copy())
        x, y, theta = (float(v) for v in self.poses[index])
        return Readings(self.now_s, scan, bool(self.bumper[index]), bool(self.ir_dock[index] >= 0),
                        heard, bool(self.docked[index]), self.actions[index], Pose(x, y, theta))

    def snapshot(self) -> dict:
        """Plain data for a live view: the time and every robot's pose and state."""
        robots = [
            {"index": i, "x": float(x), "y": float(y), "theta": float(theta),
             "docked": bool(self.docked[i]), "bumper": bool(self.bumper[i]),
             "dock_visible": bool(self.ir_dock[i] >= 0),
             "action": None if self.actions[i] is None else vars(self.actions[i]).copy()}
            for i, (x, y, theta) in enumerate(self.poses)
        ]
        return {"tick": self.tick, "t_s": self.now_s, "robots": robots}

    def run(self, seconds: float, controller: Callable[[Simulator], None] | None = None,
            realtime: bool = False, clock: Callable[[], float] = time.monotonic,
            sleep: Callable[[float], None] = time.sleep) -> None:
        """Steps for `seconds` of sim time, calling `controller(sim)` before each step."""
        end_tick = self.tick + round(seconds * 1_000_000 / self.config.tick_us)
        started_wall, started_sim = clock(), self.now_s
        while self.tick < end_tick:
            if controller is not None:
                controller(self)
            self.step()
            if realtime:
                ahead_s = (self.now_s - started_sim) - (clock() - started_wall)
                if ahead_s > 0:
                    sleep(ahead_s)
