"""Assignment: queued deliveries handed to idle robots, each trip created with its legs, the
delivery's steps, the log and the stream messages, in a few statements per trip."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable
from datetime import datetime
from types import SimpleNamespace
from typing import Any

from sqlalchemy.engine import Connection

from server.domain.assignment import IdleRobot, QueuedDelivery, match
from server.services import docks
from server.services.maps import MapView
from server.services.trip_change import Log, Publish, TripChange
from server.store import deliveries as delivery_rows
from server.store import robots as robot_rows

DISPATCH_ROUNDS = 3  # matchings tried at a submission when chosen robots are busy


def queued(connection: Connection, view: MapView) -> list[QueuedDelivery]:
    """The queued deliveries that can be carried now (their buildings joined by open tunnels)."""
    found = []
    for id_, urgent, created_at, pickup, destination in delivery_rows.queued(connection):
        start, goal = view.buildings.get(pickup), view.buildings.get(destination)
        if start and goal and view.topology.distance(start, goal) is not None:
            found.append(QueuedDelivery(id_, urgent, created_at, start))
    return found


def idle_robots(connection: Connection, held: Iterable[dict[str, Any]] = ()) -> list[IdleRobot]:
    """Online robots without a trip, and where each is; the rows a batch holds (`held`) count
    as it has changed them."""
    where = dict(robot_rows.idle(connection))
    for row in held:
        if row["online"] and row["trip_id"] is None:
            where[row["id"]] = row["last_beacon"]
        else:
            where.pop(row["id"], None)
    return [IdleRobot(robot_id, location) for robot_id, location in sorted(where.items())]


def dispatch_queue(
    connection: Connection,
    *,
    view: MapView,
    now: datetime,
    publish: Publish,
    log: Log | None = None,
) -> int:
    """Assigns queued deliveries to idle robots at once (after a submission); returns how many.

    A robot whose row another transaction holds (its own call, a batch of heartbeats) is passed
    over, and the matching is made again without it, for a few rounds at most."""
    waiting, idle, started = queued(connection, view), idle_robots(connection), 0
    for _round in range(DISPATCH_ROUNDS):
        start = functools.partial(start_trip, connection, view=view, now=now, publish=publish,
                                  log=log)  # fmt: skip
        rule = docks.pickup_rule(docks.fleet_holds(connection, view)[1], idle)  # held now
        busy, settled = _dispatch_round(connection, view, start, waiting, idle, rule)
        started += sum(robot is not None for robot in settled.values())
        waiting = [d for d in waiting if d.id not in settled]
        idle = [r for r in idle if r.id not in busy and r.id not in settled.values()]
        if not busy or not waiting:
            break
    return started


def _dispatch_round(
    connection: Connection, view: MapView, start: Callable[..., Any], waiting, idle, rule
) -> tuple[set[int], dict[int, int | None]]:
    """One matching: the robots found busy, and each delivery settled (its robot, or None if
    another transaction claimed it first)."""
    busy: set[int] = set()
    settled: dict[int, int | None] = {}
    for delivery_id, robot_id in match(waiting, idle, view.topology.distance, rule):
        robot = robot_rows.lock_idle(connection, robot_id)
        if robot is None:
            busy.add(robot_id)
            continue
        delivery = delivery_rows.claim_queued(connection, delivery_id)
        settled[delivery_id] = robot_id if delivery is not None else None
        if delivery is not None:
            start(robot, delivery)
    return busy, settled


def start_trip(
    connection: Connection,
    robot: dict[str, Any],
    delivery: dict[str, Any],
    *,
    view: MapView,
    now: datetime,
    publish: Publish,
    log: Log | None = None,
) -> SimpleNamespace:
    """Creates the trip (pickup leg started, delivery leg pending) for a locked idle robot and
    a claimed delivery, with its steps, log entries and stream messages; returns it."""
    change = TripChange.create(connection, robot, delivery, view=view, now=now, publish=publish,
                               log=log)  # fmt: skip
    change.delivery_status("assigned", reason=f"robot {robot['name']}")
    change.start_leg(change.trip.legs[0], view)
    change.publish_robot()
    change.store()
    return change.trip
