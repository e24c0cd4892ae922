"""Submitting, listing and cancelling deliveries; dwell times; the queue order over the API."""

from __future__ import annotations

import asyncio

import pytest

from tests.server.test_bad_input import assert_error


async def test_listing_filters_by_status_newest_first(hermes):
    one = await hermes.submit()
    two = await hermes.submit(pickup="Building 3", destination="Building 5", note="fragile")
    await hermes.staff_post(f"/api/v1/deliveries/{one['id']}/cancel")
    listing = (await hermes.client.get("/api/v1/deliveries", headers=hermes.staff)).json()
    assert [d["id"] for d in listing] == [two["id"], one["id"]]
    queued = await hermes.client.get("/api/v1/deliveries?status=queued", headers=hermes.staff)
    assert [d["id"] for d in queued.json()] == [two["id"]]
    assert queued.json()[0]["note"] == "fragile"
    cancelled = await hermes.delivery(one["id"])
    assert cancelled["status"] == "cancelled" and cancelled["reason"] == "cancelled by staff"


async def test_cancelling_an_assigned_delivery_frees_the_robot(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    delivery = await hermes.submit()
    start = await hermes.request_trip(robot)
    assert start["instruction"] == "start"
    response = await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/cancel")
    assert response.json()["status"] == "cancelled"
    assert (await hermes.beacon(robot, "I1"))["instruction"] == "none"
    assert (await hermes.request_trip(robot))["instruction"] == "none"
    me = (await hermes.client.get(f"/api/v1/robots/{robot.id}", headers=hermes.staff)).json()
    assert me["state"] == "idle"


async def test_mail_aboard_cannot_be_cancelled(hermes):
    robot = hermes.add_robot("r1", home="B2")
    await hermes.heartbeat(robot, docked=True, last_beacon="B2")
    delivery = await hermes.submit(pickup="Building 2")
    await hermes.request_trip(robot)
    await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/loaded")
    assert_error(
        await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/cancel"), 409, "bad_status"
    )
    assert_error(
        await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/cancel", {"x": 1}),
        422,
        "validation_error",
        "x",
    )


async def test_new_mail_goes_at_once_to_the_nearest_idle_robot(hermes):
    near_b3, near_b5 = hermes.add_robot("west", home="B3"), hermes.add_robot("north", home="B5")
    for robot, home in ((near_b3, "B3"), (near_b5, "B5")):
        await hermes.heartbeat(robot, docked=True, last_beacon=home)
    first = await hermes.submit(pickup="Building 4", destination="Building 1")
    assert first["status"] == "queued"  # the answer to the submission, as committed
    after = await hermes.delivery(first["id"])
    assert after["status"] == "assigned" and after["robot_id"] == near_b5.id  # 20 m, not 30 m
    assert (await hermes.request_trip(near_b5))["leg"] == {"kind": "pickup", "to": "B4"}
    second = await hermes.submit(pickup="Building 3", destination="Building 1")
    assert (await hermes.delivery(second["id"]))["status"] == "awaiting_load"  # already there
    assert (await hermes.request_trip(near_b3))["instruction"] == "none"


async def test_when_no_robot_is_free_urgent_then_oldest_goes_first(hermes):
    one, two = hermes.add_robot("one", home="B3"), hermes.add_robot("two", home="B2")
    oldest = await hermes.submit(pickup="Building 4", destination="Building 1")
    hermes.clock.advance(1.0)
    await hermes.submit(pickup="Building 2", destination="Building 1")
    hermes.clock.advance(1.0)
    urgent = await hermes.submit(pickup="Building 5", destination="Building 1", priority="urgent")
    await hermes.heartbeat(one, docked=True, last_beacon="B3")  # the fleet comes online
    assert (await hermes.request_trip(one))["leg"] == {"kind": "pickup", "to": "B5"}
    assert (await hermes.delivery(urgent["id"]))["robot_id"] == one.id
    await hermes.heartbeat(two, docked=True, last_beacon="B2")
    # Robot two sits at B2, but the oldest mail (at B4) goes before the newer one at its door.
    assert (await hermes.request_trip(two))["leg"] == {"kind": "pickup", "to": "B4"}
    assert (await hermes.delivery(oldest["id"]))["robot_id"] == two.id


@pytest.fixture
def settings(settings):
    """Simulation dwell times: 5 s to load, 3 s to hand over."""
    return settings.model_copy(update={"load_dwell_s": 5.0, "receipt_dwell_s": 3.0})


async def test_dwell_times_confirm_loading_and_receipt_in_simulation(hermes):
    robot = hermes.add_robot("r1", home="B2")
    await hermes.heartbeat(robot, docked=True, last_beacon="B2")
    delivery = await hermes.submit(pickup="Building 2", destination="Building 1")
    assert (await hermes.request_trip(robot))["instruction"] == "none"
    hermes.clock.advance(4.9)
    assert (await hermes.request_trip(robot))["instruction"] == "none"
    hermes.clock.advance(0.2)
    leg = await hermes.request_trip(robot)
    assert leg["leg"] == {"kind": "delivery", "to": "B1"}
    assert (await hermes.beacon(robot, "I1"))["instruction"] == "r_turn"  # heading north, east
    assert (await hermes.beacon(robot, "B1"))["instruction"] == "dock"
    assert (await hermes.request_trip(robot))["instruction"] == "none"  # asking = docked
    hermes.clock.advance(3.0)
    assert (await hermes.delivery(delivery["id"]))["status"] == "awaiting_receipt"  # reads
    await hermes.sweep()  # change nothing: the sweep confirms the receipt
    final = await hermes.delivery(delivery["id"])
    assert final["status"] == "delivered"
    assert [s["status"] for s in final["steps"]][-3:] == [
        "delivering",
        "awaiting_receipt",
        "delivered",
    ]


async def test_the_robot_returns_home_when_configured(hermes):
    hermes.app.state.settings = hermes.app.state.settings.model_copy(
        update={"return_to_dock": True}
    )
    robot = hermes.add_robot("r1", home="B3")
    await hermes.heartbeat(robot, docked=True, last_beacon="B3")
    delivery = await hermes.submit(pickup="Building 3", destination="Building 1")
    assert (await hermes.request_trip(robot))["instruction"] == "none"  # loading at B3
    hermes.clock.advance(5.0)
    assert (await hermes.request_trip(robot))["leg"] == {"kind": "delivery", "to": "B1"}
    await hermes.beacon(robot, "I1")
    await hermes.beacon(robot, "B1")
    await hermes.robot_call(robot, "events", {"type": "docked", "node": "B1"})
    await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/received")
    home = await hermes.request_trip(robot)
    assert home["leg"] == {"kind": "return", "to": "B3"}
    assert (await hermes.beacon(robot, "I1"))["instruction"] == "forward"
    assert (await hermes.beacon(robot, "B3"))["instruction"] == "dock"
    await hermes.robot_call(robot, "events", {"type": "docked"})
    me = (await hermes.client.get(f"/api/v1/robots/{robot.id}", headers=hermes.staff)).json()
    assert me["state"] == "idle" and me["last_beacon"] == "B3"


def test_a_status_sets_the_reason_given_and_some_statuses_clear_an_old_one():
    from datetime import UTC, datetime

    from server.services.status import status_change

    now = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)
    assert status_change("queued", "robot offline", now) == {
        "status": "queued",
        "updated_at": now,
        "reason": "robot offline",
    }
    assert status_change("assigned", None, now) == {"status": "assigned", "updated_at": now}
    for clearing in ("queued", "failed", "cancelled"):  # a move there without a reason
        assert status_change(clearing, None, now)["reason"] is None


async def test_a_retry_with_the_same_idempotency_key_is_the_first_delivery(hermes):
    body = {"sender": "a", "recipient": "b", "pickup": "Building 2", "destination": "Building 4"}
    headers = {**hermes.staff, "Idempotency-Key": "retry-7f3a"}
    first = await hermes.client.post("/api/v1/deliveries", json=body, headers=headers)
    again = await hermes.client.post("/api/v1/deliveries", json=body, headers=headers)
    assert first.status_code == again.status_code == 201, again.text
    assert again.json()["id"] == first.json()["id"]
    listing = (await hermes.client.get("/api/v1/deliveries", headers=hermes.staff)).json()
    assert [d["id"] for d in listing] == [first.json()["id"]]
    other = await hermes.client.post("/api/v1/deliveries", json={**body, "recipient": "c"},
                                     headers=headers)  # fmt: skip
    assert other.status_code == 409, other.text
    assert other.json()["error"]["code"] == "idempotency_key_reused"
    fresh = await hermes.client.post("/api/v1/deliveries", json=body,
                                     headers={**hermes.staff, "Idempotency-Key": "k2"})  # fmt: skip
    assert fresh.json()["id"] != first.json()["id"]


async def test_concurrent_retries_with_one_key_make_one_delivery(hermes):
    body = {"sender": "a", "recipient": "b", "pickup": "Building 2", "destination": "Building 4"}
    headers = {**hermes.staff, "Idempotency-Key": "burst"}
    answers = await asyncio.gather(
        *(hermes.client.post("/api/v1/deliveries", json=body, headers=headers) for _ in range(8))
    )
    assert {a.status_code for a in answers} == {201}
    assert len({a.json()["id"] for a in answers}) == 1
