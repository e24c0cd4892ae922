"""Trips and their legs: assigning deliveries, starting legs, arriving, and ending trips.

Each transition is one of `trip_change.py`'s, run on the rows a batch of robot calls holds
(`change`) or, for the staff's calls through the ORM, on rows read for it (`change_stored`)."""

from __future__ import annotations

import functools
from collections.abc import Callable
from datetime import datetime
from typing import TYPE_CHECKING

from sqlalchemy.orm import Session

from server.domain.assignment import match
from server.domain.robot import TripStep
from server.domain.trip import current_leg, dwell_over, is_under_way
from server.models import Delivery, Leg, Robot, Trip
from server.protocol import LegInfo, TripNone, TripStart
from server.services import dispatch, docks, events
from server.services.maps import MapView
from server.services.trip_change import TripChange
from server.settings import Settings
from server.store import deliveries as delivery_rows
from server.store.robots import Row

if TYPE_CHECKING:
    from server.services.robot_calls import Batch

Transition = Callable[[TripChange], None]


def request_trip(*, batch: Batch, robot: Row, now: datetime, settings: Settings):
    """The robot's next leg: the one under way, the next one once it may start, or a new trip."""
    waiting = TripNone(retry_after_s=settings.retry_after_s)
    trip = batch.trip_of(robot)
    if trip is not None:
        leg = current_leg(trip)
        if leg is not None and leg.status == "docking":
            change(batch, robot, lambda c: c.arrive(), now)
        if dwell_over(current_leg(trip), now, settings.load_dwell_s, settings.receipt_dwell_s):
            batch.write_robots()  # the next leg asks who holds its dock (the dock rule)
            change(batch, robot, lambda c: c.apply_dwell(batch.view, settings), now)
        leg = current_leg(trip)
        if trip.status == "active" and leg is None:  # its next leg waits for its dock
            return docks.go_on(batch=batch, robot=robot, trip=trip, now=now, settings=settings)
        if trip.status == "active":
            return _start_answer(trip, leg) if is_under_way(leg) else waiting
    trip = assign(batch=batch, robot=robot, now=now)
    trip = trip or docks.make_way(batch=batch, robot=robot, now=now)
    leg = current_leg(trip) if trip else None
    return _start_answer(trip, leg) if is_under_way(leg) else waiting


def assign(*, batch: Batch, robot: Row, now: datetime):
    """Gives the asking robot (locked by the batch) the queued delivery the matching gives it,
    if any; never one taken. The matching is made once per batch (its idle robots share it),
    and again for a robot it did not consider."""
    matching = batch.matching
    if matching is None or (matching[0] is not None and robot["id"] not in matching[0]):
        matching = batch.matching = _matching(batch)
    delivery_id = matching[1].pop(robot["id"], None)
    if delivery_id is None:
        return None
    delivery = delivery_rows.claim_queued(batch.connection, delivery_id)
    if delivery is None:  # taken meanwhile: the robot's next request is matched again
        return None
    publish, log = _outbox(batch.session)
    trip = dispatch.start_trip(batch.connection, robot, delivery, view=batch.view, now=now,
                               publish=publish, log=log)  # fmt: skip
    batch.trips[trip.id], batch.deliveries[delivery["id"]] = trip, delivery
    batch.fleet = None  # the dock rule's view of the fleet changed
    return trip


def _matching(batch: Batch) -> tuple[set[int] | None, dict[int, int]]:
    """The idle robots considered (None: all, with nothing queued), and the delivery each is
    matched with (by robot). The batch's robots count as the batch has them (a robot back
    online is idle)."""
    candidates = dispatch.queued(batch.connection, batch.view)
    if not candidates:
        return None, {}
    idle = dispatch.idle_robots(batch.connection, batch.robots.values())
    rule = docks.pickup_rule(docks.batch_fleet(batch)[1], idle)
    pairs = match(candidates, idle, batch.view.topology.distance, rule)
    return {r.id for r in idle}, {robot_id: delivery_id for delivery_id, robot_id in pairs}


def take_step(*, batch: Batch, robot: Row, step: TripStep, now: datetime) -> None:
    """Moves the robot's trip on as its report says (`server/domain/robot.py`), if it does:
    the pickup under way (once: while the delivery is assigned), or the robot arrived."""
    trip = batch.trip_of(robot)
    if trip is None:
        return
    delivery = batch.deliveries.get(trip.delivery_id)  # None: a repositioning trip
    if step == "mark_moving" and delivery is not None and delivery["status"] == "assigned":
        change(batch, robot, lambda c: c.mark_moving(), now)
    elif step == "arrive":
        change(batch, robot, lambda c: c.arrive(), now)


def change(batch: Batch, robot: Row, transition: Transition, now: datetime) -> None:
    """Runs a transition on the robot's trip as the batch holds it, and stores it."""
    trip = batch.trip_of(robot)
    publish, log = _outbox(batch.session)
    delivery = batch.deliveries.get(trip.delivery_id)  # None: a repositioning trip
    trip_change = TripChange(batch.connection, robot, delivery, trip, now=now, publish=publish,
                             log=log)  # fmt: skip
    transition(trip_change)
    trip_change.store()
    batch.fleet = None  # the dock rule's view of the fleet may have changed


def _outbox(session: Session):
    """Where a trip change of this session sends its stream messages and its log entries."""
    return (functools.partial(events.publish, session),
            functools.partial(events.log_entries, session))  # fmt: skip


def change_stored(session: Session, trip_id: int, transition: Transition, now: datetime) -> None:
    """Runs a transition on a trip's stored rows, after this session's own changes are
    flushed; the session's objects of those rows are expired (they reload as changed)."""
    events.flush(session)
    publish = functools.partial(events.publish, session)
    trip_change = TripChange.load(session.connection(), trip_id, now=now, publish=publish)
    transition(trip_change)
    trip_change.store()
    rows = [(Robot, trip_change.robot["id"]), (Trip, trip_id)]
    if trip_change.delivery is not None:  # a repositioning trip carries none
        rows.append((Delivery, trip_change.delivery["id"]))
    rows += [(Leg, leg.id) for leg in trip_change.trip.legs]
    for cls, row_id in rows:
        held = session.identity_map.get(session.identity_key(cls, row_id))
        if held is not None:
            session.expire(held)


def loaded(*, session: Session, trip_id: int, now: datetime, view: MapView, source: str) -> None:
    """The mail is aboard: the pickup leg ends and the delivery leg starts."""
    change_stored(session, trip_id, lambda c: c.loaded(view, source), now)


def received(*, session: Session, trip_id: int, now: datetime, settings: Settings,
             view: MapView, source: str) -> None:  # fmt: skip
    """The recipient has the mail: the delivery is done; the robot goes home or stays idle."""
    change_stored(session, trip_id, lambda c: c.received(view, settings, source), now)


def abort(*, session: Session, trip_id: int, now: datetime, reason: str) -> None:
    """Aborts a trip before its end; the caller decides what becomes of the delivery."""
    change_stored(session, trip_id, lambda c: c.finish("aborted", reason), now)


def _start_answer(trip, leg) -> TripStart:
    return TripStart(trip_id=str(trip.id), leg=LegInfo(kind=leg.kind, to=leg.to_node))
