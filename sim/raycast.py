"""LiDAR ray casting: a numba grid walk (Amanatides-Woo) over wall segments and circles.

`cast_scans` is the entry point; `backend="numpy"` runs the NumPy fallback instead
(`sim.raycast_numpy`), which the tests check against this one.
"""

from __future__ import annotations

import math

import numpy as np

from sim._jit import HAVE_NUMBA, njit
from sim.world import World

DEFAULT_BACKEND = "numba" if HAVE_NUMBA else "numpy"


@njit(cache=True)
def _hit_segment(ox, oy, dx, dy, segs, s):
    ex, ey = segs[s, 2] - segs[s, 0], segs[s, 3] - segs[s, 1]
    denom = dx * ey - dy * ex
    if abs(denom) < 1e-12:
        return math.inf
    wx, wy = segs[s, 0] - ox, segs[s, 1] - oy
    t = (wx * ey - wy * ex) / denom
    u = (wx * dy - wy * dx) / denom
    if t >= 0.0 and 0.0 <= u <= 1.0:
        return t
    return math.inf


@njit(cache=True)
def _hit_circle(ox, oy, dx, dy, cx, cy, r):
    fx, fy = ox - cx, oy - cy
    b = fx * dx + fy * dy
    disc = b * b - (fx * fx + fy * fy - r * r)
    if disc < 0.0:
        return math.inf
    t = -b - math.sqrt(disc)
    return t if t >= 0.0 else math.inf


@njit(cache=True)
def _walk_grid(ox, oy, dx, dy, max_m, segs, start, items, x0, y0, cell, nx, ny):
    """The distance to the first segment along a ray, visiting only the cells it crosses."""
    i, j = int(math.floor((ox - x0) / cell)), int(math.floor((oy - y0) / cell))
    if i < 0 or j < 0 or i >= nx or j >= ny:
        return math.inf
    step_i, step_j = (1 if dx > 0 else -1), (1 if dy > 0 else -1)
    next_x = x0 + (i + (1 if dx > 0 else 0)) * cell
    next_y = y0 + (j + (1 if dy > 0 else 0)) * cell
    t_x = (next_x - ox) / dx if dx != 0.0 else math.inf
    t_y = (next_y - oy) / dy if dy != 0.0 else math.inf
    dt_x = cell / abs(dx) if dx != 0.0 else math.inf
    dt_y = cell / abs(dy) if dy != 0.0 else math.inf
    best = math.inf
    while True:
        k = j * nx + i
        for n in range(start[k], start[k + 1]):
            t = _hit_segment(ox, oy, dx, dy, segs, items[n])
            best = min(best, t)
        t_exit = min(t_x, t_y)
        if best <= t_exit or t_exit > max_m:
            return best
        if t_x < t_y:
            i += step_i
            t_x += dt_x
        else:
            j += step_j
            t_y += dt_y
        if i < 0 or j < 0 or i >= nx or j >= ny:
            return best


@njit(cache=True)
def _near_circles(poses, circles, reach_m, own):
    """For each pose, the circles within reach (CSR), leaving out circle own[r], its robot."""
    n, m = poses.shape[0], circles.shape[0]
    counts = np.zeros(n + 1, dtype=np.int64)
    found = np.empty(n * m if n * m > 0 else 1, dtype=np.int32)
    total = 0
    for r in range(n):
        for c in range(m):
            if c == own[r]:
                continue
            reach = reach_m + circles[c, 2]
            if (poses[r, 0] - circles[c, 0]) ** 2 + (poses[r, 1] - circles[c, 1]) ** 2 < reach**2:
                found[total] = c
                total += 1
        counts[r + 1] = total
    return counts, found[:total]


@njit(cache=True)
def _cast_kernel(poses, angles, max_m, segs, start, items, x0, y0, cell, nx, ny,
                 circles, near_start, near_items, out):
    cos_a, sin_a = np.cos(angles), np.sin(angles)
    for r in range(poses.shape[0]):
        ox, oy, heading = poses[r, 0], poses[r, 1], poses[r, 2]
        ch, sh = math.cos(heading), math.sin(heading)
        first, last = near_start[r], near_start[r + 1]
        gaps = np.empty(last - first)  # distance from the robot to each nearby circle's edge
        for n in range(first, last):
            c = near_items[n]
            gaps[n - first] = math.hypot(circles[c, 0] - ox, circles[c, 1] - oy) - circles[c, 2]
        for b in range(angles.shape[0]):
            dx, dy = ch * cos_a[b] - sh * sin_a[b], sh * cos_a[b] + ch * sin_a[b]
            best = _walk_grid(ox, oy, dx, dy, max_m, segs, start, items, x0, y0, cell, nx, ny)
            for n in range(first, last):
                if gaps[n - first] < best:
                    c = near_items[n]
                    t = _hit_circle(ox, oy, dx, dy, circles[c, 0], circles[c, 1], circles[c, 2])
                    best = min(best, t)
            out[r, b] = best if best <= max_m else math.inf


def circles_with_robots(world: World, poses: np.ndarray, robot_radius_m: float) -> np.ndarray:
    """The world's cylinders followed by one circle per robot."""
    robots = np.column_stack([poses[:, 0], poses[:, 1], np.full(len(poses), robot_radius_m)])
    return np.ascontiguousarray(np.vstack([world.cylinders, robots]))


def cast_scans(world: World, poses: np.ndarray, angles_rad: np.ndarray, max_range_m: float,
               robot_radius_m: float, backend: str = "numba", which=None) -> np.ndarray:
    """True ranges (R, B) from each pose along each beam; inf where nothing is within range.

    Rays start at the robot's centre and see walls, box outlines, cylinders and the other
    robots; a robot does not see itself. `which` picks the robots that scan (default all).
    """
    poses = np.ascontiguousarray(poses, dtype=np.float64).reshape(-1, 3)
    which = np.arange(len(poses)) if which is None else np.asarray(which, dtype=np.int64)
    angles = np.ascontiguousarray(angles_rad, dtype=np.float64)
    circles = circles_with_robots(world, poses, robot_radius_m)
    scanners = np.ascontiguousarray(poses[which])
    if backend == "numpy":
        from sim.raycast_numpy import cast_scans_numpy

        return cast_scans_numpy(world, scanners, angles, max_range_m, circles, which)
    if backend != "numba":
        raise ValueError(f"unknown ray-casting backend {backend!r} (numba or numpy)")
    g = world.grid
    n_static = len(world.cylinders)
    near_start, near_items = _near_circles(scanners, circles, max_range_m, n_static + which)
    out = np.empty((len(scanners), len(angles)))
    _cast_kernel(scanners, angles, max_range_m, world.segments, g.start, g.items, g.x0_m,
                 g.y0_m, g.cell_m, g.nx, g.ny, circles, near_start, near_items, out)
    return out
