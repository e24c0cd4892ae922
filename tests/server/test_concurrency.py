"""Robots asking at the same moment never get the same delivery (SQLite and PostgreSQL)."""

from __future__ import annotations

import asyncio
import threading
from collections import Counter

import pytest
from sqlalchemy import select, update

from server.models import Delivery, Robot, Trip
from server.services.dispatch import claim_queued

HOMES = ["B1", "B2", "B3", "B4", "B5"]
BUILDINGS = ["Building 1", "Building 2", "Building 3", "Building 4", "Building 5"]


async def test_concurrent_requests_never_share_a_delivery(hermes):
    fleet = [hermes.add_robot(f"r{i}", home=HOMES[i % 5]) for i in range(10)]
    for i in range(6):  # queued while the fleet is offline: the robots' requests race for them
        await hermes.submit(pickup=BUILDINGS[i % 5], destination=BUILDINGS[(i + 2) % 5])
    await asyncio.gather(
        *(hermes.heartbeat(r, docked=True, last_beacon=HOMES[i % 5]) for i, r in enumerate(fleet))
    )
    starts = []
    for _round in range(3):
        answers = await asyncio.gather(*(hermes.request_trip(r) for r in fleet))
        starts += [
            (r.id, a["trip_id"])
            for r, a in zip(fleet, answers, strict=True)
            if a["instruction"] == "start"
        ]
        answers = await asyncio.gather(*(hermes.request_trip(r) for r in fleet))
    with hermes.db() as session:
        trips = session.scalars(select(Trip).where(Trip.status == "active")).all()
        deliveries = session.scalars(select(Delivery)).all()
        busy = session.scalars(select(Robot).where(Robot.trip_id.is_not(None))).all()
    assert len(trips) == 6  # every delivery found a robot
    assert Counter(t.delivery_id for t in trips).most_common(1)[0][1] == 1
    assert Counter(t.robot_id for t in trips).most_common(1)[0][1] == 1
    assert {d.status for d in deliveries} <= {"assigned", "awaiting_load"}
    assert {(r.id, r.trip_id) for r in busy} == {(t.robot_id, t.id) for t in trips}
    assert {int(trip_id) for _robot, trip_id in starts} <= {t.id for t in trips}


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
    second.join(0.5)
    # PostgreSQL skips the locked row at once; SQLite makes the second writer wait its turn.
    finished_while_locked = not second.is_alive()
    release.set()
    first.join(10)
    second.join(10)
    assert results["first"] == delivery["id"]
    assert results["second"] is None
    backend = hermes.app.state.engine.dialect.name
    assert finished_while_locked == (backend == "postgresql")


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
    near, far = hermes.add_robot("near", home="B2"), hermes.add_robot("far", home="B5")
    await hermes.heartbeat(near, docked=True, last_beacon="B2")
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
