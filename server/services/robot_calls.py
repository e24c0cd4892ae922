"""Robots' calls in batches: load what the batch needs → check each call → apply its rule →
commit once (the stream messages go out with the commit). A single call is a batch of one.

Every call checks what it can refuse (the token, a beacon the map does not have) before it
changes anything, so one robot's mistake is its own answer and the rest of the batch stands."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session, joinedload

from server.models import Delivery, Robot, Trip
from server.services import robots
from server.services.errors import DomainError
from server.services.maps import MapCache, MapView

LOADED = "hermes_batch_rows"


@dataclass
class Call:
    """One call: a robot's report (`robot_id`, its token and report) or a job of the fleet's
    (no robot), and the service that applies its rule."""

    action: Callable[..., Any]  # action(session=, view=, now=, [robot=], **kwargs)
    now: datetime
    robot_id: int | None = None
    token: str | None = None
    report: Any = None
    kwargs: dict[str, Any] = field(default_factory=dict)
    beacon: bool = False  # answered first: a robot waits for its instruction


def run_batch(session: Session, map_cache: MapCache, calls: list[Call]) -> list[Any]:
    """Each call's answer, or the DomainError refusing it; commits the batch."""
    try:
        view = map_cache.view(session)
    except DomainError as exc:  # no map yet
        return [exc] * len(calls)
    found = load_robots(session, [c.robot_id for c in calls if c.robot_id is not None])
    with session.no_autoflush:  # one flush at the commit (rules that run SQL flush first)
        outcomes = [_apply(session, view, call, found) for call in calls]
    session.commit()
    return outcomes


def _apply(session: Session, view: MapView, call: Call, found: dict[int, Robot]) -> Any:
    """One call's rule, or the DomainError that refuses it before anything is changed."""
    args = {"session": session, "view": view, "now": call.now, **call.kwargs}
    if call.robot_id is None:
        return call.action(**args)
    try:
        robot = robots.authenticate(
            robot=found.get(call.robot_id), robot_id=call.robot_id, token=call.token
        )
        robots.check_report(call.report, view)
    except DomainError as exc:
        return exc
    robots.touch(session=session, robot=robot, now=call.now)
    if call.report is not None:
        args["report"] = call.report
    return call.action(robot=robot, **args)


def load_robots(session: Session, ids: list[int]) -> dict[int, Robot]:
    """The robots, locked in id order (the order every writer takes), with their trips, legs
    and deliveries, in three queries whatever the batch's size (the session keeps them: its
    identity map alone would let them go)."""
    if not ids:
        return {}
    query = select(Robot).where(Robot.id.in_(set(ids))).order_by(Robot.id).with_for_update()
    found = {robot.id: robot for robot in session.scalars(query)}
    trip_ids = {robot.trip_id for robot in found.values() if robot.trip_id is not None}
    if trip_ids:
        trips = (
            session.scalars(
                select(Trip).where(Trip.id.in_(trip_ids)).options(joinedload(Trip.legs))
            )
            .unique()
            .all()
        )
        delivery_ids = {trip.delivery_id for trip in trips if trip.delivery_id is not None}
        deliveries = session.scalars(select(Delivery).where(Delivery.id.in_(delivery_ids))).all()
        session.info[LOADED] = (trips, deliveries)
    return found
