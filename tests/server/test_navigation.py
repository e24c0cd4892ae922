"""The turn table and the instruction at each beacon, as pure functions of the test maze."""

from __future__ import annotations

import pytest

from server.domain.navigation import NoRoute, decide, turn
from server.domain.routing import TunnelEdge, build_topology
from sim.tunnel_map import load_map, shipped_map_path


@pytest.fixture(scope="module")
def maze():
    tunnel_map = load_map(shipped_map_path("test-maze"))
    edges = [
        TunnelEdge(t.a, t.side_a, t.b, t.side_b, t.length_m, t.open) for t in tunnel_map.tunnels
    ]
    return build_topology({n.name: n.kind for n in tunnel_map.nodes}, edges)


@pytest.mark.parametrize(
    ("exit_side", "expected"),
    [
        ("south", "forward"),
        ("east", "l_turn"),
        ("west", "r_turn"),
        ("north", "u_turn"),
    ],
)
def test_turn_table_from_north(exit_side, expected):
    assert turn("north", exit_side) == expected


@pytest.mark.parametrize(
    ("entry", "exit_side", "expected"),
    [
        ("east", "west", "forward"),
        ("east", "south", "l_turn"),
        ("east", "north", "r_turn"),
        ("south", "north", "forward"),
        ("south", "west", "l_turn"),
        ("south", "east", "r_turn"),
        ("west", "east", "forward"),
        ("west", "north", "l_turn"),
        ("west", "south", "r_turn"),
        ("west", "west", "u_turn"),
    ],
)
def test_turn_table_rotates_for_other_entry_sides(entry, exit_side, expected):
    assert turn(entry, exit_side) == expected


def test_first_intersection_after_the_dock_uses_the_dock_as_entry(maze):
    # Docked at B1 (east of I1), going to B4 (north of I2): heading west, I2 is to the right.
    decision = decide(maze, beacon="I1", previous="B1", goal="B4", route=None)
    assert decision.instruction == "r_turn"
    assert decision.next == "I2"
    assert decision.route == ["I1", "I2", "B4"]


def test_a_whole_route_b5_to_b3(maze):
    route = ["B5", "I2", "I1", "B3"]
    at_i2 = decide(maze, beacon="I2", previous="B5", goal="B3", route=route)
    at_i1 = decide(maze, beacon="I1", previous="I2", goal="B3", route=route)
    at_b3 = decide(maze, beacon="B3", previous="I1", goal="B3", route=route)
    assert (at_i2.instruction, at_i2.next) == ("l_turn", "I1")
    assert (at_i1.instruction, at_i1.next) == ("r_turn", "B3")
    assert (at_b3.instruction, at_b3.next) == ("dock", None)
    assert at_i2.route == route  # on the planned route: no re-planning


def test_straight_through_is_forward(maze):
    decision = decide(maze, beacon="I1", previous="B2", goal="B4", route=["B2", "I1", "I2", "B4"])
    assert decision.instruction == "forward"


def test_off_route_beacon_replans_from_there(maze):
    # Planned B1 -> I1 -> I2 -> B4, but the robot turned into B2's dead end.
    decision = decide(maze, beacon="B2", previous="I1", goal="B4", route=["B1", "I1", "I2", "B4"])
    assert decision.route == ["B2", "I1", "I2", "B4"]
    assert (decision.instruction, decision.next) == ("u_turn", "I1")


def test_leaving_a_dock_turns_round_for_a_fresh_robot_and_one_that_arrived(maze):
    route = ["B1", "I1", "I2", "B4"]
    fresh = decide(maze, beacon="B1", previous=None, goal="B4", route=route)
    arrived = decide(maze, beacon="B1", previous="I1", goal="B4", route=route)
    assert (fresh.instruction, fresh.next) == ("u_turn", "I1")
    assert (arrived.instruction, arrived.next) == ("u_turn", "I1")


def test_a_leg_starting_at_an_intersection_with_no_way_in_needs_no_decision(maze):
    decision = decide(maze, beacon="I1", previous=None, goal="B4", route=["I1", "I2", "B4"])
    assert (decision.instruction, decision.next) == ("none", "I2")


def test_a_missed_beacon_falls_back_on_the_route(maze):
    # The report from I1 was lost: previous is B1, which is not next to I2.
    decision = decide(maze, beacon="I2", previous="B1", goal="B5", route=["B1", "I1", "I2", "B5"])
    assert decision.instruction == "r_turn"  # entered from the south, leaves east


def test_no_route_raises(maze):
    closed = build_topology(
        maze.nodes,
        [
            TunnelEdge("I1", "north", "I2", "south", 10.0, False),
            TunnelEdge("I1", "east", "B1", "west", 10.0),
        ],
    )
    with pytest.raises(NoRoute, match="no open route from I1 to B4"):
        decide(closed, beacon="I1", previous="B1", goal="B4", route=None)


def test_routing_uses_tunnel_length_and_skips_closed_tunnels():
    square = {"A": "intersection", "B": "intersection", "C": "intersection", "D": "intersection"}
    edges = [
        TunnelEdge("A", "east", "B", "west", 10.0),
        TunnelEdge("B", "north", "C", "south", 10.0),
        TunnelEdge("A", "north", "D", "south", 5.0),
        TunnelEdge("D", "east", "C", "west", 30.0),
    ]
    topology = build_topology(square, edges)
    assert topology.route("A", "C") == ["A", "B", "C"]
    assert topology.distance("A", "C") == 20.0
    edges[0] = TunnelEdge("A", "east", "B", "west", 10.0, open=False)
    assert build_topology(square, edges).route("A", "C") == ["A", "D", "C"]
    assert topology.distance(None, "C") == float("inf")


def test_a_planned_route_through_a_closed_tunnel_is_replanned():
    loop = {"A": "intersection", "B": "intersection", "C": "intersection", "D": "destination"}
    edges = [
        TunnelEdge("A", "east", "B", "west", 10.0, open=False),
        TunnelEdge("A", "north", "C", "south", 10.0),
        TunnelEdge("C", "east", "B", "north", 20.0),
        TunnelEdge("B", "east", "D", "west", 10.0),
    ]
    topology = build_topology(loop, edges)
    decision = decide(topology, beacon="A", previous=None, goal="D", route=["A", "B", "D"])
    assert decision.route == ["A", "C", "B", "D"]
