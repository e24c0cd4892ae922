"""Trips and their legs: assigning deliveries, starting legs, arriving, and ending trips."""

from __future__ import annotations

import functools
from collections.abc import Callable
from datetime import datetime

from sqlalchemy.orm import Session, selectinload

from server.domain.assignment import match
from server.domain.robot import TripStep
from server.domain.trip import current_leg, dwell_over, is_under_way
from server.models import Delivery, Leg, Robot, Trip
from server.protocol import LegInfo, TripNone, TripStart
from server.services import dispatch, docks, events
from server.services.maps import MapView
from server.services.status import set_delivery_status
from server.services.trip_change import TripChange
from server.settings import Settings

MATCHING = "hermes_matching"  # the session's matching of queued deliveries and idle robots


def request_trip(
    *, session: Session, robot: Robot, view: MapView, now: datetime, settings: Settings
) -> TripStart | TripNone:
    """The robot's next leg: the one under way, the next one once it may start, or a new trip."""
    return _next_leg(session, robot, view, now, settings)


def _next_leg(
    session: Session, robot: Robot, view: MapView, now: datetime, settings: Settings
) -> TripStart | TripNone:
    waiting = TripNone(retry_after_s=settings.retry_after_s)
    trip = current_trip(session, robot)
    if trip is not None:
        leg = current_leg(trip)
        if leg is not None and leg.status == "docking":
            arrive(session=session, trip=trip, now=now)
        apply_dwell(session=session, trip=trip, now=now, settings=settings, view=view)
        leg = current_leg(trip)
        if trip.status == "active" and leg is None:  # its next leg waits for its dock
            return docks.go_on(
                session=session, robot=robot, trip=trip, view=view, now=now, settings=settings
            )
        if trip.status == "active":
            return _start_answer(trip, leg) if is_under_way(leg) else waiting
    trip = assign(session=session, robot=robot, view=view, now=now)
    trip = trip or docks.make_way(session=session, robot=robot, view=view, now=now)
    leg = current_leg(trip) if trip else None
    return _start_answer(trip, leg) if is_under_way(leg) else waiting


def assign(*, session: Session, robot: Robot, view: MapView, now: datetime) -> Trip | None:
    """Gives the asking robot (locked by the caller) the queued delivery the matching gives it,
    if any; never one taken. The matching is made once per session (a batch of robot calls:
    its idle robots share it), and again for a robot it did not consider."""
    matching = session.info.get(MATCHING)
    if matching is None or (matching[0] is not None and robot.id not in matching[0]):
        matching = session.info[MATCHING] = _matching(session, view)
    delivery_id = matching[1].pop(robot.id, None)
    if delivery_id is None:
        return None
    connection = session.connection()
    delivery = dispatch.claim_queued(connection, delivery_id)
    if delivery is None:  # taken meanwhile: the robot's next request is matched again
        return None
    row = {column.name: getattr(robot, column.name) for column in Robot.__table__.c}
    publish = functools.partial(events.publish, session)
    trip_id = dispatch.start_trip(connection, row, delivery, view=view, now=now, publish=publish)
    session.expire(robot)  # its row changed under the ORM
    return session.get(Trip, trip_id, options=[selectinload(Trip.legs)])


def _matching(session: Session, view: MapView) -> tuple[set[int] | None, dict[int, int]]:
    """The idle robots considered (None: all, with nothing queued), and the delivery each is
    matched with (by robot)."""
    events.flush(session)  # the robots' signs of life count: a robot back online is idle
    connection = session.connection()
    candidates = dispatch.queued(connection, view)
    if not candidates:
        return None, {}
    idle = dispatch.idle_robots(connection)
    rule = docks.pickup_rule(connection, view, idle)
    pairs = match(candidates, idle, view.topology.distance, rule)
    return {r.id for r in idle}, {robot_id: delivery_id for delivery_id, robot_id in pairs}


def dispatch_queue(*, session: Session, view: MapView, now: datetime) -> int:
    """Assigns queued deliveries to idle robots at once (after a submission); returns how many.
    Its stream messages go out with the session's commit, unless it fails."""
    events.flush(session)
    messages: list[tuple[str, dict]] = []
    started = dispatch.dispatch_queue(
        session.connection(),
        view=view,
        now=now,
        publish=lambda kind, payload: messages.append((kind, payload)),
    )
    for kind, payload in messages:
        events.publish(session, kind, payload)
    return started


def take_step(*, session: Session, trip: Trip | None, step: TripStep, now: datetime) -> None:
    """Moves the trip on as a robot's report says (`server/domain/robot.py`), if it does."""
    if step == "mark_moving":
        mark_moving(session=session, trip=trip, now=now)
    elif step == "arrive":
        arrive(session=session, trip=trip, now=now)


def mark_moving(*, session: Session, trip: Trip, now: datetime) -> None:
    """The robot set off on its pickup leg: the delivery is being picked up (once)."""
    delivery = session.get(Delivery, trip.delivery_id)
    if delivery is not None and delivery.status == "assigned":
        _change(session, trip, now, lambda change: change.mark_moving())


def arrive(*, session: Session, trip: Trip, now: datetime) -> None:
    """The robot docked at its leg's destination: wait for loading or receipt, or end the trip."""
    _change(session, trip, now, lambda change: change.arrive())


def loaded(*, session: Session, trip: Trip, now: datetime, view: MapView, source: str) -> None:
    """The mail is aboard: the pickup leg ends and the delivery leg starts."""
    _change(session, trip, now, lambda change: change.loaded(view, source))


def received(
    *, session: Session, trip: Trip, now: datetime, settings: Settings, view: MapView, source: str
) -> None:
    """The recipient has the mail: the delivery is done; the robot goes home or stays idle."""
    _change(session, trip, now, lambda change: change.received(view, settings, source))


def apply_dwell(
    *, session: Session, trip: Trip, now: datetime, settings: Settings, view: MapView
) -> None:
    """In simulation, confirms loading or receipt once the configured dwell has passed."""
    if dwell_over(current_leg(trip), now, settings.load_dwell_s, settings.receipt_dwell_s):
        _change(session, trip, now, lambda change: change.apply_dwell(view, settings))


def abort(*, session: Session, trip: Trip, now: datetime, reason: str) -> None:
    """Aborts a trip before its end; the caller decides what becomes of the delivery."""
    _change(session, trip, now, lambda change: change.finish("aborted", reason))


def _change(
    session: Session, trip: Trip, now: datetime, transition: Callable[[TripChange], None]
) -> None:
    """Runs a transition of `trip_change.py` on the trip's rows, after this session's own
    changes are flushed; the session's objects of those rows are expired (they reload as
    changed), the others (a batch's other robots) are left as they are."""
    events.flush(session)
    publish = functools.partial(events.publish, session)
    change = TripChange.load(session.connection(), trip.id, now=now, publish=publish)
    transition(change)
    change.store()
    rows = [(Robot, change.robot["id"]), (Trip, trip.id)]
    rows += [(Delivery, change.delivery["id"])] if change.delivery is not None else []
    rows += [(Leg, leg.id) for leg in change.trip.legs if getattr(leg, "id", None) is not None]
    for cls, row_id in rows:
        held = session.identity_map.get(session.identity_key(cls, row_id))
        if held is not None:
            session.expire(held)


def requeue(*, session: Session, delivery: Delivery, now: datetime, reason: str) -> None:
    """Puts undelivered mail back in the queue, with the reason."""
    delivery.robot_id, delivery.trip_id = None, None
    set_delivery_status(session, delivery, "queued", now=now, reason=reason)


def current_trip(session: Session, robot: Robot) -> Trip | None:
    """The robot's trip under way, if any."""
    if robot.trip_id is None:
        return None
    return session.get(Trip, robot.trip_id, options=[selectinload(Trip.legs)])


def _start_answer(trip: Trip, leg: Leg) -> TripStart:
    return TripStart(trip_id=str(trip.id), leg=LegInfo(kind=leg.kind, to=leg.to_node))
