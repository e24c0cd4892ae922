"""The 3D view's fleet state: stream events in, robots and open deliveries out (no browser)."""

from __future__ import annotations

import pytest

from server.schemas import PoseRead as Pose
from tests.web.view3d_support import delivery_message, robot_message, trip_message
from web.view3d.feed import backoff_s
from web.view3d.fleet import FleetState, apply_event, disconnected, from_snapshot, with_map
from web.view3d.panel import deliveries_table, fleet_table, status_text
from web.view3d.sse import SseDecoder


def test_hello_connects_and_clears_the_problem():
    state = disconnected(FleetState(), "connection refused")
    state = apply_event(state, "hello", {"kinds": ["delivery", "robot"]})
    assert state.connected and state.problem is None


def test_a_robot_event_adds_the_robot_and_the_next_one_moves_it():
    state = apply_event(FleetState(), "robot", robot_message(pose=None))
    assert state.robots[1].name == "atlas" and state.robots[1].pose is None
    moved = robot_message(pose=Pose(x=12.5, y=-3.0, yaw=1.5), layer="wall_following",
                          battery=0.42, last_beacon="Loeb", docked=False, state="busy")
    state = apply_event(state, "robot", moved)
    robot = state.robots[1]
    assert robot.pose == (12.5, -3.0, 1.5) and robot.layer == "wall_following"
    assert robot.battery == 0.42 and robot.last_beacon == "Loeb" and robot.state == "busy"
    assert len(state.robots) == 1


def test_robots_are_listed_by_name():
    state = FleetState()
    for robot_id, name in ((1, "zephyr"), (2, "atlas"), (3, "hermes")):
        state = apply_event(state, "robot", robot_message(robot_id, name))
    assert [r.name for r in state.robots_by_name()] == ["atlas", "hermes", "zephyr"]


def test_deliveries_stay_while_open_and_leave_when_they_end():
    state = FleetState()
    for delivery_id in (2, 1, 3):
        state = apply_event(state, "delivery", delivery_message(delivery_id))
    state = apply_event(state, "delivery", delivery_message(1, "picking_up", robot_id=7))
    state = apply_event(state, "delivery", delivery_message(3, "delivered"))
    state = apply_event(state, "delivery", delivery_message(2, "cancelled"))
    assert [(d.id, d.status, d.robot_id) for d in state.open_deliveries()] == [
        (1, "picking_up", 7)
    ]


def test_the_snapshot_replaces_the_lists_and_keeps_the_connection():
    state = apply_event(FleetState(), "hello", {})
    state = apply_event(state, "robot", robot_message(9, "gone"))
    rows = [delivery_message(1, "failed"), delivery_message(2, "awaiting_load")]
    state = from_snapshot(state, [robot_message(1, "atlas")], rows)
    assert state.connected and list(state.robots) == [1]
    assert [d.id for d in state.open_deliveries()] == [2]


def test_disconnecting_keeps_the_last_fleet_and_says_why():
    state = apply_event(apply_event(FleetState(), "hello", {}), "robot", robot_message())
    state = disconnected(state, "the server ended the stream")
    assert not state.connected and state.problem == "the server ended the stream"
    assert state.robots[1].name == "atlas"


def test_the_map_gives_the_closed_tunnels_and_its_revision():
    tunnels = [{"a": "Loeb", "b": "Southam", "open": False}, {"a": "Loeb", "b": "Steacie",
                                                               "open": True}]
    state = with_map(FleetState(), {"revision": 3, "tunnels": tunnels})
    assert state.closed_tunnels == {"Loeb-Southam"} and state.map_revision == 3
    reopened = with_map(state, {"revision": 4, "tunnels": [tunnels[0] | {"open": True}]})
    assert reopened.closed_tunnels == frozenset() and reopened.map_revision == 4


def test_a_trip_gives_its_robot_the_route_of_the_leg_it_drives_until_it_ends():
    state = apply_event(FleetState(), "trip", trip_message(4, [("done", ["LoebDock", "Loeb"]),
                                                               ("active", ["Loeb", "Nicol"])]))
    assert state.routes == {1: ("Loeb", "Nicol")}
    state = apply_event(state, "trip", trip_message(4, [("done", ["Loeb", "Nicol"])],
                                                    status="done"))
    assert state.routes == {}


def test_the_snapshot_keeps_only_the_routes_of_robots_on_a_trip():
    state = apply_event(FleetState(), "trip", trip_message(4, [("active", ["Loeb", "Nicol"])]))
    state = apply_event(state, "trip", trip_message(5, [("active", ["UC", "Canal"])], robot_id=2))
    robots = [robot_message(1, trip_id="4"), robot_message(2, "iris", trip_id=None)]
    assert from_snapshot(state, robots, []).routes == {1: ("Loeb", "Nicol")}


def test_unknown_events_change_nothing():
    state = apply_event(FleetState(), "robot", robot_message())
    assert apply_event(state, "weather", {"rain": True}) == state


@pytest.mark.parametrize(
    ("kind", "data", "named"),
    [
        ("robot", {"name": "atlas"}, "'id'"),
        ("robot", {"id": 1}, "'name'"),
        ("robot", {"id": 1, "name": "a", "pose": {"x": 1.0}}, "bad pose"),
        ("robot", ["not", "an", "object"], "'id'"),
        ("delivery", {"id": 3}, "'status'"),
        ("trip", {"id": "4", "status": "active"}, "'robot_id'"),
    ],
)
def test_a_malformed_event_is_refused_with_what_is_missing(kind, data, named):
    with pytest.raises(ValueError, match=named):
        apply_event(FleetState(), kind, data)


def test_the_sse_decoder_reads_events_and_skips_pings():
    decoder = SseDecoder()
    lines = ["event: hello", 'data: {"kinds": []}', "", ": ping - 2026-01-05", "",
             "event:robot", "data: {\"id\":", "data: 1}", "", "event: empty", ""]
    found = [event for line in lines if (event := decoder.feed(line)) is not None]
    assert found == [("hello", '{"kinds": []}'), ("robot", '{"id":\n1}')]


def test_reconnecting_backs_off_doubling_up_to_a_cap():
    assert [backoff_s(n) for n in range(7)] == [0.5, 1.0, 2.0, 4.0, 8.0, 10.0, 10.0]


def test_the_panel_lists_the_fleet_and_the_open_deliveries():
    state = apply_event(FleetState(), "robot", robot_message(
        7, "atlas", battery=0.8, layer="wall_following", last_beacon="Loeb", online=True))
    state = apply_event(state, "delivery", delivery_message(5, "picking_up", 7,
                                                            priority="urgent"))
    assert "| atlas | yes | wall_following | 80% | Loeb |" in fleet_table(state)
    assert "| 5 (urgent) | picking up | Loeb | Nicol | atlas |" in deliveries_table(state)
    assert deliveries_table(FleetState()) == "No open deliveries."


def test_the_panel_says_when_the_stream_is_down():
    url = "http://127.0.0.1:8000"
    assert "Connecting" in status_text(FleetState(), url)
    assert "Live" in status_text(apply_event(FleetState(), "hello", {}), url)
    down = disconnected(FleetState(), "connection refused; retrying in 2.0 s")
    assert status_text(down, url) == "**○ Disconnected**: connection refused; retrying in 2.0 s"
