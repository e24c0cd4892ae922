"""Assignment in plain statements: queued deliveries handed to idle robots, each trip created
with its legs, the delivery's steps, the log and the stream messages, in a few statements per
trip (robot calls holding ORM objects of these rows expire them afterwards: `trips.assign`)."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import select
from sqlalchemy.engine import Connection

from server.domain.assignment import IdleRobot, QueuedDelivery, match
from server.models import Delivery, DeliveryStep, Event, Leg, Robot, Trip
from server.services import docks
from server.services.maps import MapView
from server.services.trip_change import Publish, TripChange

_ROBOTS, _DELIVERIES, _STEPS = Robot.__table__, Delivery.__table__, DeliveryStep.__table__
_TRIPS, _LEGS, _EVENTS = Trip.__table__, Leg.__table__, Event.__table__
DISPATCH_ROUNDS = 3  # matchings tried at a submission when chosen robots are busy


def queued(connection: Connection, view: MapView) -> list[QueuedDelivery]:
    """The queued deliveries that can be carried now (their buildings joined by open tunnels)."""
    rows = connection.execute(
        select(
            _DELIVERIES.c.id,
            _DELIVERIES.c.urgent,
            _DELIVERIES.c.created_at,
            _DELIVERIES.c.pickup,
            _DELIVERIES.c.destination,
        ).where(_DELIVERIES.c.status == "queued")
    )
    found = []
    for id_, urgent, created_at, pickup, destination in rows:
        start, goal = view.buildings.get(pickup), view.buildings.get(destination)
        if start and goal and view.topology.distance(start, goal) is not None:
            found.append(QueuedDelivery(id_, urgent, created_at, start))
    return found


def idle_robots(connection: Connection) -> list[IdleRobot]:
    """Online robots without a trip, and where each is."""
    rows = connection.execute(
        select(_ROBOTS.c.id, _ROBOTS.c.last_beacon).where(
            _ROBOTS.c.online.is_(True), _ROBOTS.c.trip_id.is_(None)
        )
    )
    return [IdleRobot(id_, location) for id_, location in rows.all()]


def claim_queued(connection: Connection, delivery_id: int) -> dict[str, Any] | None:
    """The delivery's row, locked, if it is still queued and no one else holds it."""
    row = (
        connection.execute(
            select(_DELIVERIES)
            .where(_DELIVERIES.c.id == delivery_id, _DELIVERIES.c.status == "queued")
            .with_for_update(skip_locked=True)
        )
        .mappings()
        .first()
    )
    return None if row is None else dict(row)


def lock_idle(connection: Connection, robot_id: int) -> dict[str, Any] | None:
    """The robot's row, locked, if it is online, has no trip, and no one else holds it."""
    row = (
        connection.execute(
            select(_ROBOTS)
            .where(
                _ROBOTS.c.id == robot_id, _ROBOTS.c.online.is_(True), _ROBOTS.c.trip_id.is_(None)
            )
            .with_for_update(skip_locked=True)
        )
        .mappings()
        .first()
    )
    return None if row is None else dict(row)


def dispatch_queue(
    connection: Connection, *, view: MapView, now: datetime, publish: Publish
) -> int:
    """Assigns queued deliveries to idle robots at once (after a submission); returns how many.

    A robot whose row another transaction holds (its own call, a batch of heartbeats) is passed
    over, and the matching is made again without it, for a few rounds at most."""
    waiting, idle, started = queued(connection, view), idle_robots(connection), 0
    for _round in range(DISPATCH_ROUNDS):
        rule = docks.pickup_rule(connection, view, idle)  # the docks held now
        busy, settled = _dispatch_round(connection, view, now, publish, waiting, idle, rule)
        started += sum(robot is not None for robot in settled.values())
        waiting = [d for d in waiting if d.id not in settled]
        idle = [r for r in idle if r.id not in busy and r.id not in settled.values()]
        if not busy or not waiting:
            break
    return started


def _dispatch_round(
    connection: Connection, view: MapView, now: datetime, publish: Publish, waiting, idle, rule
) -> tuple[set[int], dict[int, int | None]]:
    """One matching: the robots found busy, and each delivery settled (its robot, or None if
    another transaction claimed it first)."""
    busy: set[int] = set()
    settled: dict[int, int | None] = {}
    for delivery_id, robot_id in match(waiting, idle, view.topology.distance, rule):
        robot = lock_idle(connection, robot_id)
        if robot is None:
            busy.add(robot_id)
            continue
        delivery = claim_queued(connection, delivery_id)
        settled[delivery_id] = robot_id if delivery is not None else None
        if delivery is not None:
            start_trip(connection, robot, delivery, view=view, now=now, publish=publish)
    return busy, settled


def start_trip(
    connection: Connection,
    robot: dict[str, Any],
    delivery: dict[str, Any],
    *,
    view: MapView,
    now: datetime,
    publish: Publish,
) -> int:
    """Creates the trip (pickup leg started, delivery leg pending) for a locked idle robot and
    a claimed delivery, with its steps, log entries and stream messages; returns its id."""
    change = TripChange.create(connection, robot, delivery, view=view, now=now, publish=publish)
    change.delivery_status("assigned", reason=f"robot {robot['name']}")
    change.start_leg(change.trip.legs[0], view)
    change.publish_robot()
    change.store()
    return change.trip.id
