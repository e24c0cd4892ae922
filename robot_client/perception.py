"""Perception: raw readings (a LiDAR scan, beacon samples, bumper, dock IR) to the agent's
percepts, as pure functions; `Perception` merges them into one belief update per period.

LiDAR bearings: 0 ahead, negative on the right; a beam with no return reads infinity.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from agent.terms import Literal, atom
from robot_client.config import PerceptionConfig
from sim.robot import BeaconSample, LidarScan, Readings

MAX_RANGE_M = 12.0
RIGHT, FRONT, LEFT = (-90.0, -60.0), (-15.0, 15.0), (60.0, 90.0)


class ScanView:
    """One scan's bearings (degrees, wrapped to [-180, 180)) and ranges (no return = 12 m)."""

    def __init__(self, scan: LidarScan) -> None:
        self.bearing_deg = _bearings_deg(scan.angle_min_rad, scan.angle_increment_rad,
                                         len(scan.ranges_m))
        self.bearing_rad = np.radians(self.bearing_deg)
        self.r = np.minimum(np.where(np.isfinite(scan.ranges_m), scan.ranges_m, MAX_RANGE_M),
                            MAX_RANGE_M)

    def sector(self, sector_deg) -> np.ndarray:
        """Which beams lie in [low, high] degrees."""
        return (self.bearing_deg >= sector_deg[0]) & (self.bearing_deg <= sector_deg[1])


@lru_cache(maxsize=8)
def _bearings_deg(angle_min_rad: float, increment_rad: float, beams: int) -> np.ndarray:
    raw = np.degrees(angle_min_rad + np.arange(beams) * increment_rad)
    return (raw + 180.0) % 360.0 - 180.0


def nearest_in(view: ScanView, sector_deg) -> tuple[float, float] | None:
    """(range, bearing in degrees) of the nearest return in a sector, or None."""
    inside = view.sector(sector_deg) & (view.r < MAX_RANGE_M)
    if not inside.any():
        return None
    k = np.flatnonzero(inside)[np.argmin(view.r[inside])]
    return float(view.r[k]), float(view.bearing_deg[k])


def facing_wall(view: ScanView, config: PerceptionConfig) -> tuple[float, float] | None:
    """(D, WA): the right wall's distance and angle (0 parallel, > 0 heading into it)."""
    found = nearest_in(view, config.wall_sector_deg)
    return None if found is None else (found[0], found[1] + 90.0)


def lane_free_m(view: ScanView, heading_deg: float, half_width_m: float) -> float:
    """How far a lane `2 * half_width_m` wide, along `heading_deg`, is free of returns."""
    rel = view.bearing_rad - math.radians(heading_deg)
    along, lateral = view.r * np.cos(rel), view.r * np.sin(rel)
    hits = (along > 0) & (np.abs(lateral) <= half_width_m) & (view.r < MAX_RANGE_M)
    return float(along[hits].min()) if hits.any() else MAX_RANGE_M


def side_open(view: ScanView, sector_deg, config: PerceptionConfig) -> bool:
    """A side is open when enough of its beams read beyond 1.5 tunnel widths."""
    far = view.r[view.sector(sector_deg)] >= 1.5 * config.tunnel_width_m
    return bool(far.mean() >= config.open_fraction) if far.size else False


def intersection(view: ScanView, config: PerceptionConfig) -> tuple[float, ...] | None:
    """(F, L, U) free lane distances when two or more sides are open, else None."""
    if sum(side_open(view, sector, config) for sector in (RIGHT, FRONT, LEFT)) < 2:
        return None
    half = config.robot_width_m / 2.0
    return tuple(lane_free_m(view, b, half) for b in config.lane_bearings_deg)


def corridor(view: ScanView, config: PerceptionConfig) -> tuple[float, float] | None:
    """(O, A): offset from the corridor's centre line (> 0 right of it) and the heading into the
    right wall, when walls are seen close on both sides."""
    lo, hi = config.corridor_side_deg
    right, left = nearest_in(view, (-hi, -lo)), nearest_in(view, (lo, hi))
    if right is None or left is None or max(right[0], left[0]) > config.tunnel_width_m:
        return None
    return (left[0] - right[0]) / 2.0, right[1] + 90.0


class BeaconWindows:
    """A sliding window of recent strong samples per beacon."""

    def __init__(self, config: PerceptionConfig) -> None:
        self.config = config
        self.samples: dict[str, deque[BeaconSample]] = {}

    def add(self, samples: list[BeaconSample]) -> None:
        """Keeps every sample, a weaker one than the RSSI floor as the floor: dropping them
        would leave a faint beacon's window with only its lucky samples, and a mean as strong
        as a near one's."""
        floor = self.config.beacon_min_rssi_dbm
        for s in samples:
            window = self.samples.setdefault(s.beacon, deque(maxlen=self.config.beacon_window))
            window.append(s if s.rssi_dbm >= floor else s._replace(rssi_dbm=floor))

    def closest(self, now_s: float, current: str | None = None) -> tuple[str, float] | None:
        """(beacon, mean RSSI) of the closest beacon, keeping `current` unless beaten clearly."""
        return closest_beacon(self.samples, now_s, self.config, current)


def window_means(windows: dict, now_s: float, config: PerceptionConfig) -> dict[str, float]:
    """Each beacon's mean RSSI over its fresh samples, if it has enough of them."""
    means = {}
    for name in sorted(windows):
        fresh = [s.rssi_dbm for s in windows[name] if now_s - s.stamp_s <= config.beacon_max_age_s]
        if len(fresh) >= config.beacon_min_samples:
            means[name] = sum(fresh) / len(fresh)
    return means


def closest_beacon(windows: dict, now_s: float, config: PerceptionConfig,
                   current: str | None = None) -> tuple[str, float] | None:
    """The beacon with the highest mean, if that is strong enough to mean the robot is near it;
    `current` stays unless another beats it by the switching margin (noise would otherwise flip
    two beacons heard alike), and only while it is itself that strong: a beacon the robot has
    left behind does not hold off the one it has come to (a robot stopped between the two
    would otherwise never switch)."""
    means = window_means(windows, now_s, config)
    strong = [name for name in means if means[name] >= config.beacon_closest_min_dbm]
    if not strong:
        return None
    best = max(strong, key=lambda name: means[name])
    if current in strong and means[best] < means[current] + config.beacon_switch_margin_db:
        best = current
    return best, means[best]


@dataclass(frozen=True)
class BeliefUpdate:
    """One period's merged perception: the percepts and the closest beacon."""

    stamp_s: float
    percepts: tuple
    closest: tuple[str, float] | None
    readings: Readings


def lidar_percepts(scan: LidarScan | None, config: PerceptionConfig) -> list:
    """facingWall, intersection and corridor from one scan."""
    if scan is None:
        return []
    view, out = ScanView(scan), []
    wall = facing_wall(view, config)
    if wall is not None:
        out.append(Literal("facingWall", (round(wall[0], 3), round(wall[1], 2))))
    found = intersection(view, config)
    if found is not None:
        out.append(Literal("intersection", tuple(round(v, 2) for v in found)))
    centre = corridor(view, config)
    if centre is not None:
        out.append(Literal("corridor", (round(centre[0], 3), round(centre[1], 2))))
    return out


def body_percepts(readings: Readings) -> list:
    """bumperPressed, dockVisible and docked from the body's flags."""
    flags = (("bumperPressed", readings.bumper_pressed), ("dockVisible", readings.dock_visible),
             ("docked", readings.docked))
    return [atom(name) for name, on in flags if on]


class Perception:
    """Merges the latest reading of every source into one belief update per period, and
    keeps at most `queue_size` of them for a reasoning cycle that falls behind."""

    def __init__(self, config: PerceptionConfig) -> None:
        self.config = config
        self.windows = BeaconWindows(config)
        self.queue: deque[BeliefUpdate] = deque(maxlen=config.queue_size)
        self.dropped = 0
        self.current: str | None = None  # the closest beacon so far

    def sense(self, readings: Readings) -> BeliefUpdate:
        """Builds this period's update and queues it (the oldest goes when the queue is full)."""
        self.windows.add(readings.beacons)
        percepts = lidar_percepts(readings.lidar, self.config) + body_percepts(readings)
        closest = self.windows.closest(readings.stamp_s, self.current)
        if closest is not None:
            self.current = closest[0]
        update = BeliefUpdate(readings.stamp_s, tuple(percepts), closest, readings)
        if len(self.queue) == self.queue.maxlen:
            self.dropped += 1
        self.queue.append(update)
        return update

    def next_update(self) -> BeliefUpdate | None:
        """The oldest update not yet given to the agent."""
        return self.queue.popleft() if self.queue else None
