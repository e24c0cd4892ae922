"""Assignment in plain statements: queued deliveries handed to idle robots, each trip created
with its legs, the delivery's steps, the log and the stream messages, without the ORM.

A submission assigns at once, in its own transaction, and on SQLite that transaction holds the
database's one connection: built with the ORM it held it for 10-30 ms (its unit of work, one
flush per change), and every robot's beacon waited behind it. Here it takes a few statements
per trip. What it writes is what the ORM version wrote, in the same order; robot calls that
hold ORM objects of these rows expire them afterwards (`trips.assign`)."""

from __future__ import annotations

from collections.abc import Callable
from datetime import datetime
from types import SimpleNamespace
from typing import Any

from sqlalchemy import insert, select, update
from sqlalchemy.engine import Connection

from server.assignment import IdleRobot, QueuedDelivery, match
from server.models import Delivery, DeliveryStep, Event, Leg, Robot, Trip
from server.schemas import delivery_read, robot_read, trip_read
from server.services.maps import MapView

Publish = Callable[[str, dict[str, Any]], None]  # a stream message queued for after commit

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
        busy, settled = _dispatch_round(connection, view, now, publish, waiting, idle)
        started += sum(robot is not None for robot in settled.values())
        waiting = [d for d in waiting if d.id not in settled]
        idle = [r for r in idle if r.id not in busy and r.id not in settled.values()]
        if not busy or not waiting:
            break
    return started


def _dispatch_round(
    connection: Connection, view: MapView, now: datetime, publish: Publish, waiting, idle
) -> tuple[set[int], dict[int, int | None]]:
    """One matching: the robots found busy, and each delivery settled (its robot, or None if
    another transaction claimed it first)."""
    busy: set[int] = set()
    settled: dict[int, int | None] = {}
    for delivery_id, robot_id in match(waiting, idle, view.topology.distance):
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
    trip = _new_trip(connection, robot, delivery, view, now)
    pickup, _delivery_leg = trip.legs
    here = robot["last_beacon"]
    if here is not None:
        pickup.route = view.topology.route(here, pickup.to_node)
    changes = _Changes(connection, robot, delivery, trip, now, publish)
    changes.delivery_status("assigned", reason=f"robot {robot['name']}")
    changes.log("leg_started", {"kind": "pickup", "to": pickup.to_node, "route": pickup.route})
    robot["watch_state"] = True  # its first move makes the delivery `picking_up`
    if here == pickup.to_node:  # already at the pickup's dock: it has arrived
        pickup.status, pickup.arrived_at = "arrived", now
        robot.update(docked=True, watch_state=False)
        changes.delivery_status("picking_up")
        changes.delivery_status("awaiting_load")
    changes.store()
    return trip.id


def _new_trip(
    connection: Connection,
    robot: dict[str, Any],
    delivery: dict[str, Any],
    view: MapView,
    now: datetime,
) -> SimpleNamespace:
    """The trip's row, inserted; its two legs still in memory."""
    values = {"robot_id": robot["id"], "delivery_id": delivery["id"], "status": "active"}
    trip_id = connection.execute(
        insert(_TRIPS).values(**values, created_at=now).returning(_TRIPS.c.id)
    ).scalar_one()
    robot["trip_id"] = trip_id
    delivery.update(robot_id=robot["id"], trip_id=trip_id)
    legs = [
        _leg(trip_id, 0, "pickup", view.buildings[delivery["pickup"]], "active", now),
        _leg(trip_id, 1, "delivery", view.buildings[delivery["destination"]], "pending", None),
    ]
    return SimpleNamespace(
        id=trip_id, **values, reason=None, created_at=now, ended_at=None, legs=legs
    )


def _leg(
    trip_id: int, seq: int, kind: str, node: str, status: str, started_at: datetime | None
) -> SimpleNamespace:
    return SimpleNamespace(
        trip_id=trip_id,
        seq=seq,
        kind=kind,
        to_node=node,
        status=status,
        route=None,
        started_at=started_at,
        arrived_at=None,
        done_at=None,
    )


class _Changes:
    """What a trip's start changes, gathered in memory, then stored in a few statements."""

    def __init__(self, connection, robot, delivery, trip, now, publish) -> None:
        self.connection, self.robot, self.delivery, self.trip = connection, robot, delivery, trip
        self.now, self.publish = now, publish
        self.steps = [
            dict(row)
            for row in connection.execute(
                select(_STEPS.c.status, _STEPS.c.at, _STEPS.c.reason)
                .where(_STEPS.c.delivery_id == delivery["id"])
                .order_by(_STEPS.c.id)
            ).mappings()
        ]
        self.new_steps: list[dict[str, Any]] = []
        self.entries: list[dict[str, Any]] = []

    def delivery_status(self, status: str, reason: str | None = None) -> None:
        """As `status.set_delivery_status`: the status, its step, its log entry, its message."""
        self.delivery.update(status=status, updated_at=self.now)
        if reason is not None:
            self.delivery["reason"] = reason
        step = {"status": status, "at": self.now, "reason": reason}
        self.steps.append(step)
        self.new_steps.append({**step, "delivery_id": self.delivery["id"]})
        self.log(f"delivery_{status}", {"reason": reason})
        view = SimpleNamespace(**self.delivery, steps=[SimpleNamespace(**s) for s in self.steps])
        self.publish("delivery", delivery_read(view).model_dump(mode="json"))

    def log(self, kind: str, data: dict[str, Any]) -> None:
        self.entries.append(
            {
                "at": self.now,
                "source": "server",
                "kind": kind,
                "robot_id": self.robot["id"],
                "delivery_id": self.delivery["id"],
                "trip_id": self.trip.id,
                "data": data,
            }
        )

    def store(self) -> None:
        """Writes the legs, the robot, the delivery, the steps and the log; queues the trip's
        and the robot's messages."""
        self.connection.execute(insert(_LEGS), [vars(leg) for leg in self.trip.legs])
        robot_changes = {k: self.robot[k] for k in ("trip_id", "watch_state", "docked")}
        self.connection.execute(
            update(_ROBOTS).where(_ROBOTS.c.id == self.robot["id"]).values(**robot_changes)
        )
        delivery_changes = ("status", "updated_at", "reason", "robot_id", "trip_id")
        self.connection.execute(
            update(_DELIVERIES)
            .where(_DELIVERIES.c.id == self.delivery["id"])
            .values(**{k: self.delivery[k] for k in delivery_changes})
        )
        self.connection.execute(insert(_STEPS), self.new_steps)
        self.connection.execute(insert(_EVENTS), self.entries)
        self.publish("trip", trip_read(self.trip).model_dump(mode="json"))
        self.publish("robot", robot_read(SimpleNamespace(**self.robot)).model_dump(mode="json"))
