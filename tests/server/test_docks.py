"""A dock holds one robot, through the real app on both databases: a leg towards a held dock
waits (the robot is told so, and which dock), and starts once the holder has left; an idle
robot in the way and robots swapping docks make way; an offline robot holds nothing.

The test maze: I1 with B1 east, B2 south, B3 west and I2 north; I2 with B4 north, B5 east;
every tunnel 10 m, so from B4 the docks B1, B2, B3 are 30 m away and B5 20 m."""

from __future__ import annotations

import asyncio

from sqlalchemy import select

from server.models import Event, Leg


async def _docked_at(hermes, name: str, dock: str):
    robot = hermes.add_robot(name, home=dock)
    await hermes.heartbeat(robot, docked=True, last_beacon=dock)
    return robot


async def _loaded(hermes, delivery: dict) -> None:
    answer = await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/loaded")
    assert answer.status_code == 200, answer.text


async def _drive(hermes, robot, beacons: list[str]) -> None:
    """The robot reports each beacon of its route, then docks at the last one."""
    for beacon in beacons:
        await hermes.beacon(robot, beacon)
    assert (await hermes.beacon(robot, beacons[-1]))["instruction"] == "dock"
    await hermes.robot_call(robot, "events", {"type": "docked", "node": beacons[-1]})


async def _status(hermes, delivery: dict) -> str:
    return (await hermes.delivery(delivery["id"]))["status"]


async def test_the_second_robot_waits_docked_until_the_first_has_left_the_dock(hermes):
    r1, r2 = await _docked_at(hermes, "r1", "B2"), await _docked_at(hermes, "r2", "B5")
    d1 = await hermes.submit(pickup="Building 2", destination="Building 4")
    d2 = await hermes.submit(pickup="Building 5", destination="Building 4")
    await _loaded(hermes, d1)
    await _loaded(hermes, d2)
    first = await hermes.request_trip(r1)
    assert first["leg"] == {"kind": "delivery", "to": "B4"}
    waiting = await hermes.request_trip(r2)
    assert waiting == {
        "instruction": "none",
        "retry_after_s": 2.0,
        "wait": {"dock": "B4", "kind": "delivery", "trip_id": waiting["wait"]["trip_id"]},
    }
    assert await _status(hermes, d2) == "delivering"  # its mail aboard, the robot at B5

    await _drive(hermes, r1, ["I1", "I2", "B4"])
    assert (await hermes.request_trip(r2))["wait"]["dock"] == "B4"  # r1 docked there
    await hermes.staff_post(f"/api/v1/deliveries/{d1['id']}/received")
    assert (await hermes.request_trip(r2))["wait"]["dock"] == "B4"  # r1 idle there

    away = await hermes.request_trip(r1)  # idle in the way: sent to the nearest free dock
    assert away["instruction"] == "start" and away["leg"] == {"kind": "reposition", "to": "B1"}
    assert (await hermes.request_trip(r2))["wait"]["dock"] == "B4"  # r1 not out yet
    await hermes.robot_call(r1, "events", {"type": "undocked", "node": "B4"})
    await hermes.beacon(r1, "I2")  # r1 has left B4's tunnel
    go = await hermes.request_trip(r2)
    assert go == {
        "instruction": "start",
        "trip_id": waiting["wait"]["trip_id"],
        "leg": {"kind": "delivery", "to": "B4"},
    }
    assert (await hermes.request_trip(r2)) == go  # idempotent while under way
    await _drive(hermes, r1, ["I1", "B1"])
    assert (await hermes.request_trip(r1))["instruction"] == "none"
    with hermes.db() as session:
        kinds = [e.kind for e in session.scalars(select(Event).where(Event.robot_id == r1.id))]
    assert "trip_done" in kinds and "making_way" in kinds


async def test_a_queued_delivery_is_not_given_to_a_robot_whose_pickup_is_held(hermes):
    await _docked_at(hermes, "r1", "B2")
    r2 = await _docked_at(hermes, "r2", "B5")
    d1 = await hermes.submit(pickup="Building 2", destination="Building 4")
    d2 = await hermes.submit(pickup="Building 2", destination="Building 3")
    assert await _status(hermes, d1) == "awaiting_load"  # r1 was at B2 already
    assert (await hermes.request_trip(r2))["instruction"] == "none"
    assert await _status(hermes, d2) == "queued"  # B2 is r1's until it leaves


async def test_robots_swapping_docks_break_the_ring_through_a_free_dock(hermes):
    r1, r2 = await _docked_at(hermes, "r1", "B2"), await _docked_at(hermes, "r2", "B4")
    d1 = await hermes.submit(pickup="Building 2", destination="Building 4")
    d2 = await hermes.submit(pickup="Building 4", destination="Building 2")
    await _loaded(hermes, d1)
    await _loaded(hermes, d2)
    away = await hermes.request_trip(r1)  # r1 at B2 waits for B4, r2 at B4 for B2: a ring
    assert away["leg"] == {"kind": "reposition", "to": "B1"}  # B1, B3: 20 m; B5: 30 m
    assert (await hermes.request_trip(r2))["wait"]["dock"] == "B2"  # r1 still in B2
    await hermes.beacon(r1, "I1")
    assert (await hermes.request_trip(r2))["leg"] == {"kind": "delivery", "to": "B2"}
    await _drive(hermes, r1, ["B1"])
    assert (await hermes.request_trip(r1))["wait"]["dock"] == "B4"  # r2 not out of B4 yet
    await hermes.beacon(r2, "I2")
    assert (await hermes.request_trip(r1))["leg"] == {"kind": "delivery", "to": "B4"}
    await _drive(hermes, r2, ["I1", "B2"])
    await _drive(hermes, r1, ["I1", "I2", "B4"])
    for delivery in (d1, d2):
        await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/received")
        assert await _status(hermes, delivery) == "delivered"


async def test_a_robot_that_goes_offline_holds_its_dock_no_longer(hermes):
    r1, r2 = await _docked_at(hermes, "r1", "B2"), await _docked_at(hermes, "r2", "B5")
    d1 = await hermes.submit(pickup="Building 2", destination="Building 4")
    d2 = await hermes.submit(pickup="Building 5", destination="Building 4")
    await _loaded(hermes, d1)
    await _loaded(hermes, d2)
    assert (await hermes.request_trip(r1))["leg"]["to"] == "B4"
    await hermes.beacon(r1, "I1")
    assert (await hermes.request_trip(r2))["wait"]["dock"] == "B4"
    hermes.clock.advance(11.0)  # r1 silent past the heartbeat timeout; r2 keeps reporting
    await hermes.heartbeat(r2, docked=True, last_beacon="B5")
    assert await hermes.sweep() == 1
    assert await _status(hermes, d1) == "queued"  # its mail requeued
    assert (await hermes.request_trip(r2))["leg"] == {"kind": "delivery", "to": "B4"}


async def test_with_every_other_dock_held_a_ring_waits(hermes):
    r1, r2 = await _docked_at(hermes, "r1", "B2"), await _docked_at(hermes, "r2", "B4")
    for name, dock in (("r3", "B1"), ("r4", "B3"), ("r5", "B5")):
        await _docked_at(hermes, name, dock)
    d1 = await hermes.submit(pickup="Building 2", destination="Building 4")
    d2 = await hermes.submit(pickup="Building 4", destination="Building 2")
    await _loaded(hermes, d1)
    await _loaded(hermes, d2)
    assert (await hermes.request_trip(r1))["wait"]["dock"] == "B4"  # no dock left to go to
    assert (await hermes.request_trip(r2))["wait"]["dock"] == "B2"


async def test_openapi_documents_the_wait_and_the_repositioning_leg(hermes):
    spec = (await hermes.client.get("/openapi.json")).json()
    schemas = spec["components"]["schemas"]
    assert set(schemas["DockWait"]["required"]) == {"dock", "kind", "trip_id"}
    assert "wait" in schemas["TripNone"]["properties"]
    assert "wait" not in schemas["TripNone"].get("required", [])  # the old answer stands
    assert "reposition" in schemas["LegInfo"]["properties"]["kind"]["enum"]


async def test_two_loadings_at_once_start_one_leg_towards_the_shared_dock(hermes):
    r1, r2 = await _docked_at(hermes, "r1", "B2"), await _docked_at(hermes, "r2", "B5")
    d1 = await hermes.submit(pickup="Building 2", destination="Building 4")
    d2 = await hermes.submit(pickup="Building 5", destination="Building 4")
    await asyncio.gather(_loaded(hermes, d1), _loaded(hermes, d2))  # two transactions at once
    answers = [await hermes.request_trip(r) for r in (r1, r2)]
    assert sorted(a["instruction"] for a in answers) == ["none", "start"]
    with hermes.db() as session:
        bound = session.scalars(
            select(Leg).where(Leg.to_node == "B4", Leg.status.in_(("active", "docking")))
        ).all()
    assert len(bound) == 1
