"""Clearances between round robots and the world: walls, boxes, cylinders, other robots."""

from __future__ import annotations

import math

import numpy as np

from sim._jit import njit
from sim.world import World


@njit(cache=True)
def _segment_gap(px, py, seg):
    x1, y1, x2, y2 = seg[0], seg[1], seg[2], seg[3]
    ex, ey = x2 - x1, y2 - y1
    length2 = ex * ex + ey * ey
    t = ((px - x1) * ex + (py - y1) * ey) / length2 if length2 > 0.0 else 0.0
    t = min(1.0, max(0.0, t))
    cx, cy = x1 + t * ex, y1 + t * ey
    return math.hypot(px - cx, py - cy), cx, cy


@njit(cache=True)
def _static_clearance(px, py, radius, segs, start, items, x0, y0, cell, nx, ny, cylinders):
    best, bx, by = math.inf, px, py
    i_lo, i_hi = int((px - radius - x0) // cell), int((px + radius - x0) // cell)
    j_lo, j_hi = int((py - radius - y0) // cell), int((py + radius - y0) // cell)
    for i in range(max(i_lo, 0), min(i_hi, nx - 1) + 1):
        for j in range(max(j_lo, 0), min(j_hi, ny - 1) + 1):
            k = j * nx + i
            for n in range(start[k], start[k + 1]):
                gap, cx, cy = _segment_gap(px, py, segs[items[n]])
                if gap - radius < best:
                    best, bx, by = gap - radius, cx, cy
    for c in range(cylinders.shape[0]):
        dx, dy = cylinders[c, 0] - px, cylinders[c, 1] - py
        gap = math.hypot(dx, dy) - cylinders[c, 2] - radius
        if gap < best:
            d = math.hypot(dx, dy)
            best, bx, by = gap, px + dx / d * radius, py + dy / d * radius
    return best, bx, by


@njit(cache=True)
def _clearances(poses, radius, segs, start, items, x0, y0, cell, nx, ny, cylinders, reach):
    n = poses.shape[0]
    clear, bearing = np.full(n, math.inf), np.zeros(n)
    touch_x, touch_y = poses[:, 0].copy(), poses[:, 1].copy()
    for r in range(n):
        gap, bx, by = _static_clearance(poses[r, 0], poses[r, 1], radius + reach, segs, start,
                                        items, x0, y0, cell, nx, ny, cylinders)
        clear[r], touch_x[r], touch_y[r] = gap + reach, bx, by
    order = np.argsort(poses[:, 0])
    for a in range(n):
        i = order[a]
        for b in range(a + 1, n):
            j = order[b]
            if poses[j, 0] - poses[i, 0] > 2.0 * radius + reach:
                break
            gap = math.hypot(poses[j, 0] - poses[i, 0], poses[j, 1] - poses[i, 1]) - 2 * radius
            for me, other in ((i, j), (j, i)):
                if gap < clear[me]:
                    clear[me] = gap
                    touch_x[me] = (poses[me, 0] + poses[other, 0]) / 2
                    touch_y[me] = (poses[me, 1] + poses[other, 1]) / 2
    for r in range(n):
        angle = math.atan2(touch_y[r] - poses[r, 1], touch_x[r] - poses[r, 0]) - poses[r, 2]
        bearing[r] = (angle + math.pi) % (2 * math.pi) - math.pi
    return clear, bearing


def clearances(world: World, poses: np.ndarray, radius_m: float, reach_m: float = 0.05):
    """Each robot's gap (m) to the nearest thing, and that thing's bearing from its heading.

    Gaps beyond `reach_m` are reported as infinity (only nearby things are looked up).
    """
    g = world.grid
    poses = np.ascontiguousarray(poses, dtype=np.float64).reshape(-1, 3)
    return _clearances(poses, radius_m, world.segments, g.start, g.items, g.x0_m, g.y0_m,
                       g.cell_m, g.nx, g.ny, world.cylinders, reach_m)


def resolve_collisions(world: World, old: np.ndarray, new: np.ndarray, radius_m: float):
    """Moves back every robot whose new pose overlaps something; returns poses and who hit."""
    poses, hit = new.copy(), np.zeros(len(new), dtype=bool)
    while True:
        clear, _ = clearances(world, poses, radius_m)
        fresh = (clear < 0.0) & ~hit
        if not fresh.any():
            return poses, hit
        hit |= fresh
        poses[fresh] = old[fresh]
