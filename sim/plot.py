"""Pictures of runs: the tunnel walls and each robot's track, as a PNG (matplotlib, Agg)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.world import World


def plot_tracks(world: World, tracks: np.ndarray, path: str | Path, title: str = "") -> Path:
    """Draws walls, obstacles, docks and tracks (T, N, 2) to a PNG; returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    fig, ax = plt.subplots(figsize=(9, 9))
    _draw_world(ax, world, plt, LineCollection)
    for robot in range(tracks.shape[1]):
        ax.plot(tracks[:, robot, 0], tracks[:, robot, 1], lw=0.8, alpha=0.8)
    ax.plot(tracks[-1, :, 0], tracks[-1, :, 1], "k.", ms=3, label="robots at the end")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [m] (east)")
    ax.set_ylabel("y [m] (north)")
    ax.set_title(title or world.map.name)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _draw_world(ax, world: World, plt, line_collection) -> None:
    walls = world.segments[:, :4].reshape(-1, 2, 2)
    ax.add_collection(line_collection(walls, colors="0.2", linewidths=0.6))
    for x, y, r in world.cylinders:
        ax.add_patch(plt.Circle((x, y), r, color="tab:red"))
    docks = np.array([d.pose[:2] for d in world.docks]).reshape(-1, 2)
    ax.plot(docks[:, 0], docks[:, 1], "^", color="tab:green", ms=4, label="docks")
