"""One delivery end to end over the contract, and every status it passes through."""

from __future__ import annotations

from sqlalchemy import select

from server.models import Event

STATUSES = [
    "queued",
    "assigned",
    "picking_up",
    "awaiting_load",
    "delivering",
    "awaiting_receipt",
    "delivered",
]


async def test_a_delivery_from_submission_to_receipt(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    delivery = await hermes.submit(pickup="Building 2", destination="Building 4")
    assert delivery["status"] == "queued"

    start = await hermes.request_trip(robot)
    assert start["instruction"] == "start"
    assert start["leg"] == {"kind": "pickup", "to": "B2"}
    assert (await hermes.delivery(delivery["id"]))["status"] == "assigned"
    assert await hermes.request_trip(robot) == start  # idempotent while the leg is under way

    # Docked at B1 (east of I1), bound for B2 (south of I1): heading west, south is on the left.
    first = await hermes.beacon(robot, "I1")
    assert first == {
        "instruction": "l_turn",
        "node": "I1",
        "next": "B2",
        "trip_id": start["trip_id"],
    }
    assert (await hermes.delivery(delivery["id"]))["status"] == "picking_up"
    assert (await hermes.beacon(robot, "B2"))["instruction"] == "dock"
    await hermes.robot_call(robot, "events", {"type": "docked", "node": "B2", "detail": ""})
    assert (await hermes.delivery(delivery["id"]))["status"] == "awaiting_load"
    waiting = await hermes.request_trip(robot)
    assert waiting == {"instruction": "none", "retry_after_s": 2.0}

    loaded = await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/loaded")
    assert loaded.status_code == 200 and loaded.json()["status"] == "delivering"
    leg2 = await hermes.request_trip(robot)
    assert leg2 == {
        "instruction": "start",
        "trip_id": start["trip_id"],
        "leg": {"kind": "delivery", "to": "B4"},
    }
    assert (await hermes.beacon(robot, "I1"))["instruction"] == "forward"  # from B2, north to I2
    assert (await hermes.beacon(robot, "I2"))["instruction"] == "forward"
    assert (await hermes.beacon(robot, "B4"))["instruction"] == "dock"
    await hermes.heartbeat(robot, docked=True, last_beacon="B4")
    assert (await hermes.delivery(delivery["id"]))["status"] == "awaiting_receipt"

    received = await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/received")
    assert received.json()["status"] == "delivered"
    final = await hermes.delivery(delivery["id"])
    assert [s["status"] for s in final["steps"]] == STATUSES
    assert set(final["timestamps"]) == set(STATUSES)
    assert (await hermes.beacon(robot, "I2"))["instruction"] == "none"  # no trip any more
    assert (await hermes.request_trip(robot))["instruction"] == "none"


async def test_the_event_log_records_reports_and_decisions(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    await hermes.submit(pickup="Building 1", destination="Building 3")
    await hermes.request_trip(robot)
    with hermes.db() as session:
        kinds = [e.kind for e in session.scalars(select(Event).order_by(Event.id))]
    assert kinds.index("state") < kinds.index("delivery_assigned")
    assert "delivery_awaiting_load" in kinds  # the robot was already docked at the pickup
