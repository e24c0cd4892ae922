"""Sensor models: LiDAR noise and dropout, beacon RSSI, the dock's IR field, sensor schedules.

Every function that draws noise takes the `numpy.random.Generator` to draw from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from statistics import NormalDist

import numpy as np

from sim._jit import njit


@dataclass(frozen=True)
class SensorConfig:
    """Rates, ranges and noise of the simulated sensors (defaults: Create 3 + RPLidar + BLE)."""

    lidar_rate_hz: float = 10.0
    lidar_beams: int = 360
    lidar_min_m: float = 0.15
    lidar_max_m: float = 12.0
    lidar_noise_frac: float = 0.01  # Gaussian range noise, sigma as a fraction of the range
    lidar_dropout: float = 0.005  # chance that a beam returns nothing
    beacon_rate_hz: float = 3.0  # samples per second of every beacon in range
    beacon_rssi_1m_dbm: float = -59.0
    beacon_noise_db: float = 3.5
    beacon_max_m: float = 30.0  # nothing is heard from farther (3-D distance)
    beacon_min_m: float = 0.5  # the path-loss law is floored here
    receiver_height_m: float = 0.0
    wall_attenuation_db: float = 0.0  # per wall between robot and beacon; 0 turns it off
    ir_range_m: float = 1.0
    ir_cone_deg: float = 50.0  # full angle of the dock's IR field


def beam_angles_rad(config: SensorConfig) -> np.ndarray:
    """Beam bearings from -180 degrees; 0 is straight ahead, negative angles on the right."""
    return -math.pi + np.arange(config.lidar_beams) * (2.0 * math.pi / config.lidar_beams)


def draw_lidar_noise(rngs, rows, beams: int) -> np.ndarray:
    """Standard normal draws (R, 2 * beams) for one sweep per robot, each from its generator."""
    draws = np.empty((len(rows), 2 * beams))
    for k, row in enumerate(rows):
        rngs[row].standard_normal(out=draws[k])
    return draws


def apply_lidar_noise(true_m: np.ndarray, draws: np.ndarray, config: SensorConfig) -> np.ndarray:
    """Readings from true ranges (R, B): Gaussian noise, dropouts, misses as infinity.

    The first B draws of a row scale the range noise; a beam drops out when its second draw
    exceeds the normal quantile of 1 - dropout, which happens with probability `dropout`.
    """
    beams = true_m.shape[-1]
    ranges = true_m * (1.0 + config.lidar_noise_frac * draws[..., :beams])
    dropped = draws[..., beams:] > _dropout_quantile(config.lidar_dropout)
    valid = (ranges >= config.lidar_min_m) & (ranges <= config.lidar_max_m) & ~dropped
    return np.where(valid, ranges, np.inf)


@lru_cache(maxsize=8)
def _dropout_quantile(dropout: float) -> float:
    return math.inf if dropout <= 0 else NormalDist().inv_cdf(1.0 - dropout)


def lidar(world, pose, rng: np.random.Generator, config: SensorConfig | None = None,
          robot_radius_m: float = 0.164) -> np.ndarray:
    """One noisy 360-beam sweep from a pose (x, y, theta) in a world with no other robots."""
    from sim.raycast import DEFAULT_BACKEND, cast_scans

    config = config or SensorConfig()
    true_m = cast_scans(world, np.asarray(pose, dtype=np.float64).reshape(1, 3),
                        beam_angles_rad(config), config.lidar_max_m, robot_radius_m,
                        backend=DEFAULT_BACKEND)
    return noisy_ranges(true_m[0], config, rng)


def noisy_ranges(true_m: np.ndarray, config: SensorConfig, rng: np.random.Generator) -> np.ndarray:
    """One LiDAR reading from true ranges (B,), drawing its noise from `rng`."""
    draws = draw_lidar_noise([rng], [0], true_m.shape[-1])
    return apply_lidar_noise(true_m[None, :], draws, config)[0]


def mean_rssi_dbm(distance_m, config: SensorConfig):
    """The path-loss law: -59 dBm at 1 m, falling 20 dB per decade, floored at 0.5 m."""
    d = np.maximum(np.asarray(distance_m, dtype=np.float64), config.beacon_min_m)
    return config.beacon_rssi_1m_dbm - 20.0 * np.log10(d)


def beacon_distances_m(xy: np.ndarray, beacons: np.ndarray, config: SensorConfig) -> np.ndarray:
    """3-D distances (N, K) from robot receivers to beacons."""
    dx = xy[:, None, 0] - beacons[None, :, 0]
    dy = xy[:, None, 1] - beacons[None, :, 1]
    dz = config.receiver_height_m - beacons[None, :, 2]
    return np.sqrt(dx * dx + dy * dy + dz * dz)


def rssi_samples(distances_m: np.ndarray, walls: np.ndarray, config: SensorConfig,
                 rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """One robot's scan of all beacons: (indices heard, RSSI in dBm) for those within range."""
    heard = np.flatnonzero(distances_m <= config.beacon_max_m)
    noise = rng.standard_normal(len(heard)) * config.beacon_noise_db
    rssi = mean_rssi_dbm(distances_m[heard], config) + noise
    return heard, rssi - config.wall_attenuation_db * walls[heard]


@njit(cache=True)
def walls_between(x, y, beacons, segs):
    """How many segments the straight line from (x, y) to each beacon crosses."""
    counts = np.zeros(beacons.shape[0])
    for k in range(beacons.shape[0]):
        bx, by = beacons[k, 0], beacons[k, 1]
        for s in range(segs.shape[0]):
            x1, y1, x2, y2 = segs[s, 0], segs[s, 1], segs[s, 2], segs[s, 3]
            d1 = (x2 - x1) * (y - y1) - (y2 - y1) * (x - x1)
            d2 = (x2 - x1) * (by - y1) - (y2 - y1) * (bx - x1)
            d3 = (bx - x) * (y1 - y) - (by - y) * (x1 - x)
            d4 = (bx - x) * (y2 - y) - (by - y) * (x2 - x)
            if d1 * d2 < 0.0 and d3 * d4 < 0.0:
                counts[k] += 1.0
    return counts


def ir_visible(poses: np.ndarray, docks: np.ndarray, config: SensorConfig) -> np.ndarray:
    """Which dock's IR field each robot is in (index, or -1): within range and the cone.

    `docks` rows are (emitter x, emitter y, axis x, axis y). The Create 3's IR receiver is
    omnidirectional, so the robot's heading does not matter.
    """
    if len(docks) == 0:
        return np.full(len(poses), -1)
    dx = poses[:, None, 0] - docks[None, :, 0]
    dy = poses[:, None, 1] - docks[None, :, 1]
    distance = np.hypot(dx, dy)
    along = dx * docks[None, :, 2] + dy * docks[None, :, 3]
    cos_half = math.cos(math.radians(config.ir_cone_deg / 2.0))
    inside = (distance <= config.ir_range_m) & (along >= cos_half * distance) & (distance > 0)
    return np.where(inside.any(axis=1), inside.argmax(axis=1), -1)


def due(tick: int, rate_hz: float, tick_us: int, phase_ticks) -> np.ndarray:
    """Whether a sensor sampling at `rate_hz` fires on this tick, in exact integer arithmetic."""
    rate_mhz = int(round(rate_hz * 1000))
    phase = np.asarray(phase_ticks, dtype=np.int64)
    now = ((tick + phase) * tick_us * rate_mhz) // 1_000_000_000
    before = ((tick - 1 + phase) * tick_us * rate_mhz) // 1_000_000_000
    return now > before


def period_ticks(rate_hz: float, tick_us: int) -> int:
    """Ticks between samples of a sensor, rounded up (used to spread phases)."""
    return max(1, math.ceil(1_000_000 / (rate_hz * tick_us)))
