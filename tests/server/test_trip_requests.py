"""`request_trip` from a robot on a trip: asking again changes nothing (the same leg, `none` at
a dock), and the next request sees every change made to the trip meanwhile."""

from __future__ import annotations

from sqlalchemy import func, select

from server.models import Event, Robot


def _events(hermes) -> int:
    with hermes.db() as session:
        return session.scalar(select(func.count()).select_from(Event))


async def _on_a_pickup(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    delivery = await hermes.submit(pickup="Building 2", destination="Building 4")
    start = await hermes.request_trip(robot)
    assert start["leg"] == {"kind": "pickup", "to": "B2"}
    return robot, delivery, start


async def test_asking_again_mid_leg_gives_the_same_leg_and_counts_as_a_sign_of_life(hermes):
    robot, _delivery, start = await _on_a_pickup(hermes)
    await hermes.beacon(robot, "I1")
    logged = _events(hermes)
    hermes.clock.advance(7.0)
    assert await hermes.request_trip(robot) == start
    with hermes.db() as session:
        assert session.get(Robot, robot.id).last_seen_at == hermes.clock()
    assert _events(hermes) == logged  # asking again decides nothing new


async def test_a_cancellation_is_seen_by_the_next_request(hermes):
    robot, delivery, _start = await _on_a_pickup(hermes)
    await hermes.request_trip(robot)
    cancelled = await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/cancel")
    assert cancelled.status_code == 200
    assert await hermes.request_trip(robot) == {"instruction": "none", "retry_after_s": 2.0}
    assert (await hermes.beacon(robot, "I1"))["instruction"] == "none"


async def test_a_requeue_is_seen_by_the_next_request(hermes):
    robot, delivery, start = await _on_a_pickup(hermes)
    hermes.clock.advance(11.0)  # past the heartbeat timeout: offline, the mail requeued
    await hermes.sweep()
    listed = await hermes.client.get("/api/v1/robots", headers=hermes.staff)
    assert listed.json()[0]["online"] is False
    assert (await hermes.delivery(delivery["id"]))["status"] == "queued"
    again = await hermes.request_trip(robot)  # back online: the mail is its again, a new trip
    assert again["instruction"] == "start" and again["trip_id"] != start["trip_id"]
    assert again["leg"] == {"kind": "pickup", "to": "B2"}


async def test_waiting_at_the_dock_is_none_until_staff_confirm(hermes):
    robot, delivery, _start = await _on_a_pickup(hermes)
    await hermes.beacon(robot, "I1")
    assert (await hermes.beacon(robot, "B2"))["instruction"] == "dock"
    first = await hermes.request_trip(robot)  # docking: asking makes it arrive
    assert first == {"instruction": "none", "retry_after_s": 2.0}
    assert (await hermes.delivery(delivery["id"]))["status"] == "awaiting_load"
    hermes.clock.advance(60.0)
    await hermes.heartbeat(robot, docked=True, last_beacon="B2")
    assert await hermes.request_trip(robot) == first  # no dwell configured: it waits
    await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/loaded")
    leg = await hermes.request_trip(robot)
    assert leg["leg"] == {"kind": "delivery", "to": "B4"}


async def test_another_robots_token_is_refused_on_a_trip(hermes):
    robot, _delivery, _start = await _on_a_pickup(hermes)
    other = hermes.add_robot("r2", home="B3")
    await hermes.heartbeat(other, docked=True, last_beacon="B3")
    wrong = await hermes.client.post(robot.path("request_trip"), json={}, headers=other.headers)
    assert wrong.status_code == 403
