"""Starting poses for a fleet: spread along the tunnels, each keeping to its right-hand wall."""

from __future__ import annotations

import math

import numpy as np

from sim.geometry import node_half_sizes_m
from sim.map_model import TunnelMap

RIGHT_WALL_GAP_M = 0.5  # [m] from the robot's centre to its right-hand wall


def _lanes(m: TunnelMap) -> list[tuple[tuple[float, float], tuple[float, float], float]]:
    """The straight tunnel pieces clear of node squares: (start, end, width)."""
    half, lanes = node_half_sizes_m(m), []
    for tunnel in m.tunnels:
        path = m.path_of(tunnel)
        for k, (p, q) in enumerate(zip(path, path[1:], strict=False)):
            length = math.dist(p, q)
            ux, uy = (q[0] - p[0]) / length, (q[1] - p[1]) / length
            cut_p = half[tunnel.a] + 0.5 if k == 0 else 2.0
            cut_q = half[tunnel.b] + 0.5 if k == len(path) - 2 else 2.0
            if length - cut_p - cut_q > 0.5:
                start = (p[0] + ux * cut_p, p[1] + uy * cut_p)
                end = (q[0] - ux * cut_q, q[1] - uy * cut_q)
                lanes.append((start, end, m.width_of(tunnel)))
    return lanes


def spawn_poses(m: TunnelMap, count: int) -> np.ndarray:
    """`count` poses (x, y, theta) spaced evenly along all tunnels, alternating direction."""
    lanes = _lanes(m)
    lengths = np.array([math.dist(a, b) for a, b, _ in lanes])
    spots = (np.arange(count) + 0.5) * lengths.sum() / count
    edges = np.concatenate([[0.0], np.cumsum(lengths)])
    poses = np.empty((count, 3))
    for i, s in enumerate(spots):
        k = min(int(np.searchsorted(edges, s, side="right")) - 1, len(lanes) - 1)
        (ax, ay), (bx, by), width = lanes[k]
        f = (s - edges[k]) / lengths[k]
        ux, uy = (bx - ax) / lengths[k], (by - ay) / lengths[k]
        sign = 1.0 if i % 2 == 0 else -1.0
        offset = width / 2.0 - RIGHT_WALL_GAP_M  # to the right of the direction of travel
        x = ax + f * (bx - ax) + uy * offset * sign
        y = ay + f * (by - ay) - ux * offset * sign
        poses[i] = (x, y, math.atan2(uy * sign, ux * sign))
    return poses
