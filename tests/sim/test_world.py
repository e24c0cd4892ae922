"""The world generated from a map: walls, end caps, open intersections, docks, beacons, export."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sim.collide import clearances
from sim.tunnel_map import shipped_map_path


def free(world, x: float, y: float, reach_m: float = 0.5) -> float:
    """The clearance of a point robot (radius 0) at (x, y)."""
    clear, _ = clearances(world, np.array([[x, y, 0.0]]), 0.0, reach_m=reach_m)
    return float(clear[0])


def test_tunnels_are_three_metres_between_walls(maze_world):
    assert free(maze_world, 5.0, 0.0, reach_m=2.0) == pytest.approx(1.5)
    assert free(maze_world, 0.0, -5.0, reach_m=2.0) == pytest.approx(1.5)


def test_intersections_are_open_and_corners_are_walled(maze_world):
    assert free(maze_world, 0.0, 0.0, reach_m=2.0) == pytest.approx(math.hypot(1.5, 1.5))
    assert free(maze_world, 1.5, 1.5, reach_m=0.5) == pytest.approx(0.0, abs=1e-12)


def test_dead_ends_are_capped(maze_world):
    assert free(maze_world, 11.0, 0.0, reach_m=1.0) == pytest.approx(0.5)  # B1's end wall


def test_every_wall_is_a_tenth_of_a_metre_thick(maze_world):
    walls = maze_world.export_geometry()["walls"]
    assert len(walls) == maze_world.wall_count
    assert {w["size"][1] for w in walls} == {0.1}
    # 6 tunnels x 2 walls x 7 m between node squares, I2's closed west face, 3 faces per dead end
    assert sum(w["size"][0] for w in walls) == pytest.approx(6 * 2 * 7.0 + 3.0 + 5 * 3 * 3.0)


def test_docks_sit_half_a_metre_inside_each_dead_end(maze_world):
    assert len(maze_world.docks) == 5
    dock = maze_world.dock_at("B2")  # B2 is south of I1: its end wall is at y = -11.5
    assert dock.emitter_xy == (0.0, -11.5)
    assert dock.pose[:2] == (0.0, -11.0)
    assert dock.pose[2] == pytest.approx(-math.pi / 2)
    assert dock.axis_out == (0.0, 1.0)


def test_beacons_hang_three_metres_up_at_every_node(maze_world):
    assert maze_world.beacon_names == ("I1", "I2", "B1", "B2", "B3", "B4", "B5")
    assert maze_world.beacons[:, 2].tolist() == [3.0] * 7
    assert maze_world.beacons[1, :2].tolist() == [0.0, 10.0]


def test_export_geometry_is_plain_json(campus_world):
    data = json.loads(json.dumps(campus_world.export_geometry()))
    source = json.loads(shipped_map_path("carleton").read_text())  # the map file itself
    shapes = [o["shape"] for o in source["obstacles"]]
    assert data["name"] == source["name"] == "carleton"
    assert len(data["cylinders"]) == shapes.count("cylinder") > 0
    assert len(data["boxes"]) == shapes.count("box") > 0
    box = next(o for o in source["obstacles"] if o["shape"] == "box")
    assert data["boxes"][0]["size"][:2] == box["size_m"]
    # a beacon at every node, a dock at every destination
    assert [b["name"] for b in data["beacons"]] == [n["name"] for n in source["nodes"]]
    destinations = [n["name"] for n in source["nodes"] if n["kind"] == "destination"]
    assert [d["node"] for d in data["docks"]] == destinations and destinations
    assert data["bounds"]["x_min"] < 0 < data["bounds"]["x_max"]
