"""Submitting, listing and cancelling deliveries; dwell times; the queue order over the API."""

from __future__ import annotations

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


async def test_urgent_mail_goes_first_and_to_the_nearest_robot(hermes):
    near_b3, near_b5 = hermes.add_robot("west", home="B3"), hermes.add_robot("north", home="B5")
    for robot, home in ((near_b3, "B3"), (near_b5, "B5")):
        await hermes.heartbeat(robot, docked=False, last_beacon=home)
    normal = await hermes.submit(pickup="Building 4", destination="Building 1")
    urgent = await hermes.submit(pickup="Building 3", destination="Building 1", priority="urgent")
    # The urgent one (pickup B3) goes to the robot at B3; the other waits for the north robot.
    assert (await hermes.request_trip(near_b5))["leg"] == {"kind": "pickup", "to": "B4"}
    assert (await hermes.delivery(urgent["id"]))["status"] == "queued"
    assert (await hermes.request_trip(near_b3))["instruction"] == "none"  # already at B3
    assert (await hermes.delivery(urgent["id"]))["status"] == "awaiting_load"
    assert (await hermes.delivery(normal["id"]))["robot_id"] == near_b5.id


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
