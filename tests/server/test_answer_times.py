"""Times in answers are ISO 8601 in UTC and are the instants the virtual clock gave, even when
the clock itself keeps another zone (the server's clock comes from outside)."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta, timezone

import pytest

from tests.server.conftest import FakeClock

OTTAWA_SUMMER = timezone(timedelta(hours=-4))


@pytest.fixture
def clock() -> FakeClock:
    """The app's clock, in a zone other than UTC: 09:00 in Ottawa is 13:00 UTC."""
    return FakeClock(datetime(2026, 6, 1, 9, 0, tzinfo=OTTAWA_SUMMER))


def utc_instant(text: str) -> datetime:
    """Parses an ISO 8601 time, requiring it to say UTC."""
    parsed = datetime.fromisoformat(text)
    assert text.endswith(("Z", "+00:00")), f"{text!r} is not in UTC"
    assert parsed.utcoffset() == timedelta(0)
    return parsed


def at(clock: FakeClock) -> datetime:
    """The clock's reading as a UTC instant."""
    return clock().astimezone(UTC)


async def test_a_deliverys_times_are_the_clocks_instants_in_utc(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    hermes.clock.advance(61.5)
    submitted = await hermes.submit(pickup="Building 2", destination="Building 3")
    expected = {"queued": at(hermes.clock), "assigned": at(hermes.clock)}  # r1 is idle
    assert utc_instant(submitted["created_at"]) == expected["queued"]
    hermes.clock.advance(7.25)
    await hermes.heartbeat(robot, docked=False, last_beacon="B1")
    expected["picking_up"] = at(hermes.clock)
    await hermes.beacon(robot, "I1")
    await hermes.beacon(robot, "B2")
    hermes.clock.advance(20.0)
    await hermes.robot_call(robot, "events", {"type": "docked", "node": "B2"})
    expected["awaiting_load"] = at(hermes.clock)
    hermes.clock.advance(30.0)
    await hermes.staff_post(f"/api/v1/deliveries/{submitted['id']}/loaded")
    expected["delivering"] = at(hermes.clock)
    got = await hermes.delivery(submitted["id"])
    assert {s["status"]: utc_instant(s["at"]) for s in got["steps"]} == expected
    assert {k: utc_instant(v) for k, v in got["timestamps"].items()} == expected
    assert utc_instant(got["created_at"]) == expected["queued"]
    assert utc_instant(got["updated_at"]) == expected["delivering"]


async def test_the_list_of_deliveries_gives_the_same_utc_times(hermes):
    hermes.clock.advance(3600.0)
    submitted = await hermes.submit()
    listed = await hermes.client.get("/api/v1/deliveries", headers=hermes.staff)
    [row] = listed.json()
    assert utc_instant(row["created_at"]) == at(hermes.clock) == utc_instant(row["updated_at"])
    assert row["id"] == submitted["id"]


async def test_a_robots_last_heartbeat_is_the_clocks_instant_in_utc(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    hermes.clock.advance(12.75)
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    one = await hermes.client.get(f"/api/v1/robots/{robot.id}", headers=hermes.staff)
    listed = await hermes.client.get("/api/v1/robots", headers=hermes.staff)
    assert utc_instant(one.json()["last_seen_at"]) == at(hermes.clock)
    assert [utc_instant(r["last_seen_at"]) for r in listed.json()] == [at(hermes.clock)]
