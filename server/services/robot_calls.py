"""Robots' calls in batches: load what the batch needs → check each call → apply its rule →
store → commit once (the stream messages go out with the commit). A single call is a batch
of one.

Every call checks what it can refuse (the token, a beacon the map does not have) before it
changes anything, so one robot's mistake is its own answer and the rest of the batch stands."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from types import SimpleNamespace
from typing import Any

from sqlalchemy.engine import Connection
from sqlalchemy.orm import Session

from server.services import robots
from server.services.errors import DomainError
from server.services.maps import MapCache, MapView
from server.store import deliveries as delivery_rows
from server.store import robots as robot_rows
from server.store import trips as trip_rows
from server.store.robots import Row


@dataclass
class Call:
    """One call: a robot's report (`robot_id`, its token and report) or a job of the fleet's
    (no robot), and the service that applies its rule."""

    action: Callable[..., Any]  # a robot's: action(batch=, robot=, now=, [report=], **kwargs);
    now: datetime  # a job's: action(session=, view=, now=, **kwargs)
    robot_id: int | None = None
    token: str | None = None
    report: Any = None
    kwargs: dict[str, Any] = field(default_factory=dict)
    beacon: bool = False  # answered first: a robot waits for its instruction


@dataclass
class Batch:
    """What a batch of robot calls holds: its robots' rows (locked), their trips with their
    legs, and the trips' deliveries, as plain rows the rules change and the store writes."""

    session: Session
    view: MapView
    robots: dict[int, Row]
    trips: dict[int, SimpleNamespace]
    deliveries: dict[int, Row]
    loaded: dict[int, Row] = field(default_factory=dict)  # the robots' rows as loaded
    matching: Any = None  # the queued deliveries matched with idle robots, made once
    fleet: Any = None  # the dock rule's view of the fleet, read once (`docks.batch_fleet`)

    @property
    def connection(self) -> Connection:
        """The batch's connection (its transaction)."""
        return self.session.connection()

    def write_robots(self) -> None:
        """Writes the robots' state as the batch has changed it so far, so that a query of
        the whole fleet (the dock rule's) sees it."""
        robot_rows.write_state(self.connection, list(self.robots.values()), self.loaded)
        self.loaded = {robot_id: dict(row) for robot_id, row in self.robots.items()}

    def trip_of(self, robot: Row) -> SimpleNamespace | None:
        """The robot's trip under way, if any."""
        return None if robot["trip_id"] is None else self.trips.get(robot["trip_id"])


def run_batch(session: Session, map_cache: MapCache, calls: list[Call]) -> list[Any]:
    """Each call's answer, or the DomainError refusing it; stores the robots and commits."""
    try:
        view = map_cache.view(session)
    except DomainError as exc:  # no map yet
        return [exc] * len(calls)
    batch = load(session, view, {c.robot_id for c in calls if c.robot_id is not None})
    heard: dict[int, Row] = {}
    outcomes = [_apply(batch, call, heard) for call in calls]
    robot_rows.write_state(batch.connection, list(heard.values()), batch.loaded)
    session.commit()
    return outcomes


def load(session: Session, view: MapView, ids: set[int]) -> Batch:
    """The robots, locked in id order (the order every writer takes), with their trips, legs
    and deliveries, in four queries whatever the batch's size."""
    connection = session.connection()
    found = robot_rows.lock(connection, ids)
    trips = trip_rows.load(connection, {r["trip_id"] for r in found.values() if r["trip_id"]})
    carried = {trip.delivery_id for trip in trips.values() if trip.delivery_id is not None}
    deliveries = delivery_rows.rows(connection, carried)
    loaded = {robot_id: dict(row) for robot_id, row in found.items()}
    return Batch(session, view, found, trips, deliveries, loaded)


def _apply(batch: Batch, call: Call, heard: dict[int, Row]) -> Any:
    """One call's rule, or the DomainError that refuses it before anything is changed."""
    if call.robot_id is None:
        return call.action(session=batch.session, view=batch.view, now=call.now, **call.kwargs)
    try:
        robot = robots.authenticate(
            robot=batch.robots.get(call.robot_id), robot_id=call.robot_id, token=call.token
        )
        robots.check_report(call.report, batch.view)
    except DomainError as exc:
        return exc
    robots.touch(batch=batch, robot=robot, now=call.now)
    heard[robot["id"]] = robot
    args = {"batch": batch, "robot": robot, "now": call.now, **call.kwargs}
    if call.report is not None:
        args["report"] = call.report
    return call.action(**args)
