"""Pure NumPy ray casting: the fallback for numba, and the naive baseline of the benchmark."""

from __future__ import annotations

import numpy as np

from sim.world import World


def rays_vs_segments(origin: np.ndarray, directions: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """Distances (B,) from one origin along unit directions (B, 2) to the nearest segment."""
    if len(segs) == 0:
        return np.full(len(directions), np.inf)
    ex, ey = segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1]
    wx, wy = segs[:, 0] - origin[0], segs[:, 1] - origin[1]
    dx, dy = directions[:, :1], directions[:, 1:]
    denom = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (wx * ey - wy * ex) / denom
        u = (wx * dy - wy * dx) / denom
    ok = (np.abs(denom) >= 1e-12) & (t >= 0) & (u >= 0) & (u <= 1)
    return np.where(ok, t, np.inf).min(axis=1)


def rays_vs_circles(origin: np.ndarray, directions: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """Distances (B,) from one origin along unit directions to the nearest circle's edge."""
    if len(circles) == 0:
        return np.full(len(directions), np.inf)
    fx, fy = origin[0] - circles[:, 0], origin[1] - circles[:, 1]
    b = directions[:, :1] * fx + directions[:, 1:] * fy
    disc = b * b - (fx * fx + fy * fy - circles[:, 2] ** 2)
    with np.errstate(invalid="ignore"):
        t = -b - np.sqrt(disc)
    return np.where((disc >= 0) & (t >= 0), t, np.inf).min(axis=1)


def _beams(pose: np.ndarray, angles: np.ndarray) -> np.ndarray:
    return np.column_stack([np.cos(pose[2] + angles), np.sin(pose[2] + angles)])


def cast_scans_numpy(world: World, poses: np.ndarray, angles: np.ndarray, max_range_m: float,
                     circles: np.ndarray, which: np.ndarray, naive: bool = False) -> np.ndarray:
    """Like `cast_scans`, one robot at a time; segments filtered by distance unless naive.

    `poses[r]` belongs to robot `which[r]`, whose own circle is left out.
    """
    segs, n_static = world.segments, len(world.cylinders)
    out = np.empty((len(poses), len(angles)))
    for r, pose in enumerate(poses):
        near_segs = segs if naive else segs[_segments_within(segs, pose, max_range_m)]
        others = np.delete(circles, n_static + which[r], axis=0)
        directions = _beams(pose, angles)
        best = np.minimum(rays_vs_segments(pose, directions, near_segs),
                          rays_vs_circles(pose, directions, others))
        out[r] = np.where(best <= max_range_m, best, np.inf)
    return out


def _segments_within(segs: np.ndarray, pose: np.ndarray, reach_m: float) -> np.ndarray:
    """A mask of the segments whose bounding box comes within reach of the pose."""
    lo_x, hi_x = np.minimum(segs[:, 0], segs[:, 2]), np.maximum(segs[:, 0], segs[:, 2])
    lo_y, hi_y = np.minimum(segs[:, 1], segs[:, 3]), np.maximum(segs[:, 1], segs[:, 3])
    return ((lo_x <= pose[0] + reach_m) & (hi_x >= pose[0] - reach_m)
            & (lo_y <= pose[1] + reach_m) & (hi_y >= pose[1] - reach_m))
