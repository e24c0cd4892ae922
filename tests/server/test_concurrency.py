"""Robots asking at the same moment never get the same delivery (SQLite and PostgreSQL)."""

from __future__ import annotations

import asyncio
import threading
from collections import Counter

import pytest
from sqlalchemy import select, update

from server.models import Delivery, Robot, Trip
from server.store.deliveries import claim_queued

HOMES = ["B1", "B2", "B3", "B4", "B5"]
BUILDINGS = ["Building 1", "Building 2", "Building 3", "Building 4", "Building 5"]


async def test_concurrent_requests_never_share_a_delivery(hermes):
    homes = [HOMES[2 + i % 3] for i in range(10)]  # away from the pickups: each leg starts
    fleet = [hermes.add_robot(f"r{i}", home=home) for i, home in enumerate(homes)]
    for i in range(6):  # queued while the fleet is offline: the robots' requests race for them
        await hermes.submit(pickup=BUILDINGS[i % 2], destination=BUILDINGS[2 + i % 3])
    pairs = zip(fleet, homes, strict=True)
    await asyncio.gather(*(hermes.heartbeat(r, docked=True, last_beacon=h) for r, h in pairs))
    trip_of: dict[int, str] = {}  # the trip each robot's answers name, once it has one
    for _round in range(6):
        answers = await asyncio.gather(*(hermes.request_trip(r) for r in fleet))
        for robot, answer in zip(fleet, answers, strict=True):
            if robot.id in trip_of:  # asking again mid-leg: the same trip, every time
                assert answer["instruction"] == "start", answer
            if answer["instruction"] == "start":
                assert trip_of.setdefault(robot.id, answer["trip_id"]) == answer["trip_id"]
    with hermes.db() as session:
        trips = session.scalars(select(Trip).where(Trip.status == "active")).all()
        deliveries = session.scalars(select(Delivery)).all()
        busy = session.scalars(select(Robot).where(Robot.trip_id.is_not(None))).all()
        legs = [t.legs[0] for t in trips]
    # one robot at a time heads for each pickup dock (B1, B2): the other four wait queued
    assert len(trips) == 2
    assert Counter(t.delivery_id for t in trips).most_common(1)[0][1] == 1
    assert Counter(t.robot_id for t in trips).most_common(1)[0][1] == 1
    assert Counter(d.status for d in deliveries) == {"assigned": 2, "queued": 4}
    assert sorted(leg.to_node for leg in legs) == ["B1", "B2"] and {leg.kind for leg in legs} == {
        "pickup"
    }
    assert {(r.id, r.trip_id) for r in busy} == {(t.robot_id, t.id) for t in trips}
    assert {(r, int(t)) for r, t in trip_of.items()} == {(t.robot_id, t.id) for t in trips}


async def test_a_delivery_being_claimed_cannot_be_claimed_twice(hermes):
    delivery = await hermes.submit()
    holding, release = threading.Event(), threading.Event()
    results: dict[str, object] = {}

    def first_claim():
        with hermes.db() as session:
            row = claim_queued(session.connection(), delivery["id"])
            session.execute(
                update(Delivery).where(Delivery.id == row["id"]).values(status="assigned")
            )
            holding.set()
            release.wait(10)
            session.commit()
            results["first"] = row["id"]

    def second_claim():
        with hermes.db() as session:
            results["second"] = claim_queued(session.connection(), delivery["id"])
            session.commit()

    first = threading.Thread(target=first_claim)
    first.start()
    assert holding.wait(10)
    second = threading.Thread(target=second_claim)
    second.start()
    if hermes.app.state.engine.dialect.name == "postgresql":
        second.join(10)  # it skips the locked row: done while the first still holds it
        assert not second.is_alive() and "first" not in results
    # (SQLite makes the second writer wait its turn: it reads the row once the first is done)
    release.set()
    first.join(10)
    second.join(10)
    assert results["first"] == delivery["id"]
    assert results["second"] is None


async def test_a_burst_of_robot_calls_does_not_starve_staff_calls(hermes):
    """More concurrent robot calls than worker threads, with staff calls among them: each is
    answered (no request may hold a connection while it waits for a thread)."""
    fleet = [hermes.add_robot(f"r{i}", home=HOMES[i % 5]) for i in range(60)]
    await asyncio.gather(
        *(hermes.heartbeat(r, last_beacon=HOMES[i % 5]) for i, r in enumerate(fleet))
    )
    async with asyncio.timeout(60):
        answers = await asyncio.gather(
            *(
                hermes.client.post(r.path("beacon"), json={"beacon": "I1"}, headers=r.headers)
                for r in fleet
            ),
            *(hermes.client.get("/api/v1/deliveries", headers=hermes.staff) for _ in range(10)),
            *(
                hermes.staff_post(
                    "/api/v1/deliveries",
                    {
                        "sender": "a",
                        "recipient": "b",
                        "pickup": BUILDINGS[i],
                        "destination": BUILDINGS[(i + 1) % 5],
                    },
                )
                for i in range(5)
            ),
        )
    assert [a.status_code for a in answers] == [200] * 70 + [201] * 5


@pytest.mark.parametrize(
    "db_url", [pytest.param("postgres", marks=pytest.mark.postgres)], indirect=True
)
async def test_a_submission_passes_over_a_robot_whose_row_is_busy(hermes):
    # PostgreSQL only: on SQLite a transaction holding a row holds the whole database.
    # to B2: 20 m from B1, 30 m from B5 (a robot at B2 itself would hold it: the only taker)
    near, far = hermes.add_robot("near", home="B1"), hermes.add_robot("far", home="B5")
    await hermes.heartbeat(near, docked=True, last_beacon="B1")
    await hermes.heartbeat(far, docked=True, last_beacon="B5")
    holding, release = threading.Event(), threading.Event()

    def hold_near():
        with hermes.db() as session:
            session.scalars(select(Robot).where(Robot.id == near.id).with_for_update()).one()
            holding.set()
            release.wait(10)
            session.commit()

    holder = threading.Thread(target=hold_near)
    holder.start()
    assert holding.wait(10)
    try:
        delivery = await hermes.submit(pickup="Building 2")
    finally:
        release.set()
        holder.join(10)
    with hermes.db() as session:
        trip = session.scalars(select(Trip)).one()
    assert trip.robot_id == far.id and trip.delivery_id == delivery["id"]
    assert (await hermes.delivery(delivery["id"]))["status"] == "assigned"
