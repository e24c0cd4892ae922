"""`hermes experiment`: spots from the map's geometry, trials of the real agent, honest verdicts.

Every verdict is checked against the trajectory's end and the map file's own geometry (node
positions, tunnel sides, the 3 m width), not against the experiment's code.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace

import pytest

from agent.parser import parse
from hermes_cli import main
from robot_client.config import PROGRAM, load_config
from robot_client.experiment.run import run_experiment
from robot_client.experiment.spots import find_spots
from robot_client.experiment.trials import WorldCache, run_trial
from sim.tunnel_map import load_map, shipped_map_path

CONFIG = load_config()
MAZE_FILE = json.loads(shipped_map_path("test-maze").read_text())
NODES = {n["name"]: n for n in MAZE_FILE["nodes"]}
HALF = MAZE_FILE["tunnel_width_m"] / 2  # every node's square, every tunnel's half width
SIDE = {"north": (0, 1), "east": (1, 0), "south": (0, -1), "west": (-1, 0)}
# the exit direction of each manoeuvre, from the direction of travel (x, y)
EXIT = {"forward": lambda x, y: (x, y), "l_turn": lambda x, y: (-y, x),
        "r_turn": lambda x, y: (y, -x), "u_turn": lambda x, y: (-x, -y)}


def sides_of(node: str) -> dict[str, str]:
    """side -> neighbour, from the map file's tunnels."""
    found = {}
    for t in MAZE_FILE["tunnels"]:
        if t["a"] == node:
            found[t["side_a"]] = t["b"]
        if t["b"] == node:
            found[t["side_b"]] = t["a"]
    return found


def branch_of(node: str, x: float, y: float) -> str | None:
    """The tunnel side of `node` whose corridor holds (x, y) at least 2 m beyond the square."""
    n = NODES[node]
    for side, (vx, vy) in SIDE.items():
        along = (x - n["x"]) * vx + (y - n["y"]) * vy
        across = -(x - n["x"]) * vy + (y - n["y"]) * vx
        if side in sides_of(node) and along >= HALF + 2.0 and abs(across) <= HALF:
            return side
    return None


def side_of(vector) -> str:
    return next(s for s, v in SIDE.items() if v == tuple(round(c) for c in vector))


@pytest.fixture(scope="module")
def maze_results():
    return run_experiment(load_map(shipped_map_path("test-maze")), 2, 7, CONFIG)


def test_intersection_spots_are_every_turn_the_maze_allows():
    spots = find_spots(load_map(shipped_map_path("test-maze")), 0.4)
    found = {(s.node, s.entry, s.instruction, s.exit) for name, group in spots.items()
             if name.startswith("intersection") for s in group}
    expected = set()
    for node in ("I1", "I2"):  # the map's intersections with three tunnels or more
        for entry in sides_of(node):
            travel = tuple(-c for c in SIDE[entry])
            for manoeuvre, rotate in EXIT.items():
                exit_side = side_of(rotate(*travel))
                if exit_side in sides_of(node):
                    expected.add((node, entry, manoeuvre, exit_side))
    assert found == expected and len(expected) == 25  # I1: 4 x 4; I2: 3 x 3


def test_each_spot_starts_in_its_tunnel_on_the_wall_line_heading_in():
    spots = find_spots(load_map(shipped_map_path("test-maze")), 0.4)
    docks = {s.node for s in spots["docking"]}
    assert docks == {n for n, v in NODES.items() if v["kind"] == "destination"}
    for group in spots.values():
        for s in group:
            x, y, heading = s.start_pose()
            n, (vx, vy) = NODES[s.node], SIDE[s.entry]
            along = (x - n["x"]) * vx + (y - n["y"]) * vy
            right = (x - n["x"]) * -vy + (y - n["y"]) * vx  # the robot's right, heading in
            assert HALF < along < 10.0 - HALF, s.label  # in the corridor, out of the squares
            assert HALF - right == pytest.approx(0.4)  # the setpoint from the right-hand wall
            assert (math.cos(heading), math.sin(heading)) == pytest.approx((-vx, -vy), abs=1e-9)


def test_every_verdict_agrees_with_where_the_robot_ended(maze_results):
    for name, runs in maze_results.items():
        assert len(runs) == 2, name
        for r in runs:
            x, y, _ = r.pose
            s = r.spot
            if name.startswith("intersection"):
                travel = tuple(-c for c in SIDE[s.entry])
                wanted = side_of(EXIT[s.instruction](*travel))
                assert r.ok == (branch_of(s.node, x, y) == wanted), (r.spot.label, r.why)
            elif name == "docking":
                n, (vx, vy) = NODES[s.node], SIDE[s.entry]
                dock = (n["x"] - vx * (HALF - 0.5), n["y"] - vy * (HALF - 0.5))
                assert r.ok == (math.dist((x, y), dock) < 0.1), r.why
            elif name == "collision":
                obstacle = s.map.obstacles[-1]  # the one the experiment placed
                ox = NODES[obstacle.near]["x"] + obstacle.dx_m
                oy = NODES[obstacle.near]["y"] + obstacle.dy_m
                vx, vy = SIDE[s.entry]
                assert r.ok == ((ox - x) * vx + (oy - y) * vy >= 1.5 and r.collisions >= 1)
            else:
                n, (vx, vy) = NODES[s.node], SIDE[s.entry]
                wall = HALF - ((x - n["x"]) * -vy + (y - n["y"]) * vx)
                assert r.ok == (abs(wall - 0.4) <= 0.05 and r.collisions == 0)
            assert r.ok, (name, r.spot.label, r.why)  # and the agent does it (the target)


def test_a_wrong_turn_is_a_failure():
    # told r_turn where the trial wants the left branch: the robot goes right, and it counts
    spot = next(s for s in find_spots(load_map(shipped_map_path("test-maze")), 0.4)
                ["intersection_left"] if s.node == "I1" and s.entry == "south")
    told = replace(spot, instruction="r_turn")
    r = run_trial(told, 0, 1, CONFIG, WorldCache())
    assert not r.ok and branch_of("I1", *r.pose[:2]) == "east"
    assert r.why == "took the east branch, not the west one"


def test_a_disabled_behaviour_is_a_failure():
    text = PROGRAM.read_text()
    without = re.sub(r"\+dockVisible : .*?!handleDocking\.", "", text, flags=re.S)
    assert without != text
    program = parse(without, "hermes-without-docking.asl")
    spot = find_spots(load_map(shipped_map_path("test-maze")), 0.4)["docking"][0]
    r = run_trial(spot, 0, 1, CONFIG, WorldCache(), program=program)
    assert not r.ok and r.why == "ran out of time"


def test_the_command_writes_its_figures_and_plots(tmp_path, capsys):
    out, figures = tmp_path / "plots", tmp_path / "figures.json"
    assert main(["experiment", "--trials", "1", "--seed", "2", "--map", "test-maze",
                 "--json", str(figures), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    report = json.loads(figures.read_text())
    assert set(report) == {"behaviours", "wall_distance_m", "reasoning_us"}
    assert set(report["behaviours"]) == {
        "wall_following", "intersection_forward", "intersection_left", "intersection_right",
        "intersection_u_turn", "docking", "collision"}
    for name, b in report["behaviours"].items():
        assert (b["trials"], b["successes"]) == (1, 1), name
        assert f"{name}: 1 trials" in printed
    assert set(report["wall_distance_m"]) == {"mean", "std"}
    assert abs(report["wall_distance_m"]["mean"] - 0.4) <= 0.05
    stages = report["reasoning_us"]
    assert stages["cycles"] > 0 and {"sense", "deliberate", "act", "total"} <= set(stages)
    for png in ("success.png", "wall_distance.png", "reasoning.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_map_without_intersections_says_so(tmp_path, capsys):
    corridor = {"name": "corridor", "tunnel_width_m": 3.0, "nodes": [
        {"name": "A", "kind": "destination", "building": "A", "x": 0.0, "y": 0.0},
        {"name": "B", "kind": "destination", "building": "B", "x": 20.0, "y": 0.0}],
        "tunnels": [{"a": "A", "side_a": "east", "b": "B", "side_b": "west", "length_m": 20.0}]}
    path, figures = tmp_path / "corridor.json", tmp_path / "figures.json"
    path.write_text(json.dumps(corridor))
    assert main(["experiment", "--trials", "1", "--map", str(path), "--json", str(figures),
                 "--behaviour", "wall_following", "--behaviour", "intersection_left"]) == 0
    report = json.loads(figures.read_text())["behaviours"]
    assert report["intersection_left"]["trials"] == 0
    assert "no intersection where l_turn" in report["intersection_left"]["missing"]
    assert "intersection_left: skipped, no intersection" in capsys.readouterr().out
    assert report["wall_following"] == {**report["wall_following"], "trials": 1, "successes": 1}
