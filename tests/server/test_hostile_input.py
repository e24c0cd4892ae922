"""Honest robots beside a hostile one (issue 15, finding 1): every report has its own outcome, and
values no column can hold are refused before they reach a batch."""

from __future__ import annotations

import asyncio
import json

import pytest
from sqlalchemy import select

from server.models import Robot

HOMES = ["B1", "B2", "B3", "B4", "B5"]
ROUNDS = 6
HOSTILE_BODIES = [
    b'{"layer": "x", "battery": 0.5, "docked": false, "pose": {"x": NaN, "y": 0, "yaw": 0}}',
    b'{"layer": "x", "battery": 0.5, "docked": false, "pose": {"x": 1e999, "y": 0, "yaw": 0}}',
    b'{"layer": "x\\u0000y", "battery": 0.5, "docked": false}',
]
HOSTILE_BEACONS = [
    b'{"beacon": "I1", "rssi_dbm": NaN}',
    b'{"beacon": "I1", "rssi_dbm": -Infinity}',
    b'{"beacon": "I1\\u0000", "rssi_dbm": -60.0}',
]


async def _honest_round(hermes, fleet) -> list[int]:
    """One heartbeat and one beacon from each honest robot: their statuses."""
    calls = []
    for i, robot in enumerate(fleet):
        state = {"layer": "wall_following", "battery": 0.9, "docked": False,
                 "last_beacon": HOMES[i % 5], "pose": {"x": 1.0, "y": 2.0, "yaw": 0.5}}  # fmt: skip
        calls.append(hermes.client.post(robot.path("state"), json=state, headers=robot.headers))
        beacon = {"beacon": "I1", "rssi_dbm": -61.5}
        calls.append(hermes.client.post(robot.path("beacon"), json=beacon, headers=robot.headers))
    return [response.status_code for response in await asyncio.gather(*calls)]


async def _hostile_round(hermes, hostile) -> list[int]:
    """Every hostile report the finding lists, at once: their statuses."""
    json_type = {**hostile.headers, "content-type": "application/json"}
    calls = [
        hermes.client.post(hostile.path("state"), content=body, headers=json_type)
        for body in HOSTILE_BODIES
    ] + [
        hermes.client.post(hostile.path("beacon"), content=body, headers=json_type)
        for body in HOSTILE_BEACONS
    ]
    for robot_id in ("9223372036854775808", "2147483648", "-1", "0"):
        calls.append(
            hermes.client.post(
                f"/api/v1/robots/{robot_id}/state",
                json={"layer": "x", "battery": 0.5, "docked": False},
                headers={"Authorization": "Bearer anything"},
            )
        )
    return [response.status_code for response in await asyncio.gather(*calls)]


async def test_honest_robots_never_hear_a_hostile_ones_failure(hermes):
    fleet = [hermes.add_robot(f"honest{i}", home=HOMES[i % 5]) for i in range(12)]
    hostile = hermes.add_robot("hostile", home="B1")
    honest, refused = [], []
    for _ in range(ROUNDS):
        results = await asyncio.gather(
            _honest_round(hermes, fleet), _hostile_round(hermes, hostile)
        )
        honest += results[0]
        refused += results[1]
    errors = [status for status in honest if status != 200]
    print(f"honest robots: {len(errors)} errors in {len(honest)} calls "
          f"({len(errors) / len(honest):.1%}); hostile calls: {len(refused)}")  # fmt: skip
    assert errors == []
    assert set(refused) <= {403, 404, 422}, refused  # each refused as the client's own mistake
    assert 500 not in refused and 503 not in refused


async def test_a_hostile_robot_s_honest_heartbeat_is_still_stored(hermes):
    """A robot that once sent NaN is refused that report, and its next good one is stored."""
    robot = hermes.add_robot("r1")
    headers = {**robot.headers, "content-type": "application/json"}
    response = await hermes.client.post(robot.path("state"), content=HOSTILE_BODIES[0],
                                        headers=headers)  # fmt: skip
    assert response.status_code == 422, response.text
    assert response.json()["error"]["field"] == "pose.x"
    await hermes.heartbeat(robot, battery=0.42)
    with hermes.db() as session:
        stored = session.scalars(select(Robot).where(Robot.id == robot.id)).one()
        assert stored.online and stored.battery == 0.42


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"layer": "x", "battery": True, "docked": False}, "battery"),
        ({"layer": "x", "battery": "0.5", "docked": False}, "battery"),
        ({"layer": "x", "battery": 0.5, "docked": "yes"}, "docked"),
        ({"layer": "x", "battery": 0.5, "docked": 1}, "docked"),
        (
            {"layer": "x", "battery": 0.5, "docked": False, "pose": {"x": 1e7, "y": 0, "yaw": 0}},
            "pose.x",
        ),  # fmt: skip
        (
            {"layer": "x", "battery": 0.5, "docked": False, "pose": {"x": 0, "y": 0, "yaw": 99}},
            "pose.yaw",
        ),  # fmt: skip
        ({"layer": "x\u0000", "battery": 0.5, "docked": False}, "layer"),
    ],
)
async def test_loose_state_values_are_refused(hermes, body, field):
    robot = hermes.add_robot("r1")
    response = await hermes.client.post(robot.path("state"), json=body, headers=robot.headers)
    assert response.status_code == 422, response.text
    assert response.json()["error"] == {**response.json()["error"], "field": field}


@pytest.mark.parametrize(
    ("rssi", "field"),
    [(True, "rssi_dbm"), ("-60", "rssi_dbm"), (50.0, "rssi_dbm"), (-500.0, "rssi_dbm")],
)
async def test_loose_beacon_values_are_refused(hermes, rssi, field):
    robot = hermes.add_robot("r1")
    body = {"beacon": "I1", "rssi_dbm": rssi}
    response = await hermes.client.post(robot.path("beacon"), json=body, headers=robot.headers)
    assert response.status_code == 422, response.text
    assert response.json()["error"]["field"] == field


async def test_integers_are_accepted_where_a_float_is_asked(hermes):
    """A JSON number without a fraction is still a number (the robot client sends floats)."""
    robot = hermes.add_robot("r1")
    await hermes.heartbeat(robot, battery=1, pose={"x": 3, "y": -4, "yaw": 0})
    assert (await hermes.beacon(robot, "I1"))["node"] == "I1"


def test_hostile_bodies_are_what_they_claim():
    """The test's own bodies parse as the hostile values they are meant to carry."""
    assert json.loads(HOSTILE_BODIES[0])["pose"]["x"] != json.loads(HOSTILE_BODIES[0])["pose"]["x"]
    assert json.loads(HOSTILE_BEACONS[1])["rssi_dbm"] == float("-inf")


@pytest.mark.parametrize(
    "raw", ["9223372036854775808", "2147483648", "0", "-3", "1.0", "+1", "1e3"]
)
async def test_ids_beyond_every_column_are_refused_with_the_field(hermes, raw):
    for path, field in [(f"/api/v1/deliveries/{raw}", "delivery_id"),
                        (f"/api/v1/robots/{raw}", "robot_id")]:  # fmt: skip
        response = await hermes.client.get(path, headers=hermes.staff)
        assert response.status_code == 422, (path, response.text)
        assert response.json()["error"]["field"] == field
    response = await hermes.staff_post(f"/api/v1/deliveries/{raw}/cancel")
    assert response.status_code == 422, response.text


async def test_the_largest_id_is_an_ordinary_404(hermes):
    response = await hermes.client.get("/api/v1/deliveries/2147483647", headers=hermes.staff)
    assert response.status_code == 404, response.text


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"sender": "   "}, "sender"),
        ({"recipient": "Dr.\u0000Ada"}, "recipient"),
        ({"recipient": "Dr. \u202eadA"}, "recipient"),
        ({"sender": "Mail\nroom"}, "sender"),
        ({"note": "ok\u0000"}, "note"),
    ],
)
async def test_names_need_a_visible_character_and_no_controls(hermes, change, field):
    body = {"sender": "a", "recipient": "b", "pickup": "Building 2",
            "destination": "Building 4", **change}  # fmt: skip
    response = await hermes.staff_post("/api/v1/deliveries", body)
    assert response.status_code == 422, response.text
    assert response.json()["error"]["field"] == field


async def test_a_robot_named_only_spaces_is_refused(hermes):
    response = await hermes.staff_post("/api/v1/robots", {"name": "   "})
    assert response.status_code == 422, response.text
    assert response.json()["error"]["field"] == "name"


async def test_a_note_keeps_its_newlines(hermes):
    delivery = await hermes.submit(note="fragile\nkeep upright")
    assert delivery["note"] == "fragile\nkeep upright"
