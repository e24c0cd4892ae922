"""Trips and their legs: assigning deliveries, starting legs, arriving, and ending trips."""

from __future__ import annotations

import functools
from datetime import datetime, timedelta

from sqlalchemy.orm import Session, selectinload

from server.assignment import choose_delivery
from server.models import Delivery, Leg, Robot, Trip
from server.protocol import LegInfo, TripNone, TripStart
from server.services import dispatch, events
from server.services.maps import MapView
from server.services.status import publish_robot, publish_trip, set_delivery_status
from server.settings import Settings

UNDER_WAY = ("active", "docking")


def request_trip(
    *, session: Session, robot: Robot, view: MapView, now: datetime, settings: Settings
) -> TripStart | TripNone:
    """The robot's next leg: the one under way, the next one once it may start, or a new trip."""
    answer = _next_leg(session, robot, view, now, settings)
    session.commit()
    return answer


def _next_leg(
    session: Session, robot: Robot, view: MapView, now: datetime, settings: Settings
) -> TripStart | TripNone:
    waiting = TripNone(retry_after_s=settings.retry_after_s)
    session.refresh(robot, with_for_update=True)
    trip = current_trip(session, robot)
    if trip is not None:
        leg = current_leg(trip)
        if leg is not None and leg.status == "docking":
            arrive(session=session, trip=trip, now=now)
        apply_dwell(session=session, trip=trip, now=now, settings=settings, view=view)
        leg = current_leg(trip)
        if trip.status == "active":
            return _start_answer(trip, leg) if leg and leg.status in UNDER_WAY else waiting
    trip = assign(session=session, robot=robot, view=view, now=now)
    leg = current_leg(trip) if trip else None
    return _start_answer(trip, leg) if leg and leg.status in UNDER_WAY else waiting


def assign(*, session: Session, robot: Robot, view: MapView, now: datetime) -> Trip | None:
    """Gives the asking robot (locked by the caller) the queued delivery it is nearest to, if
    any; never one taken."""
    session.flush()
    connection = session.connection()
    candidates = dispatch.queued(connection, view)
    if not candidates:
        return None
    idle = dispatch.idle_robots(connection)
    while candidates:
        chosen = choose_delivery(robot.id, candidates, idle, view.topology.distance)
        if chosen is None:
            return None
        delivery = dispatch.claim_queued(connection, chosen)
        if delivery is not None:
            row = {column.name: getattr(robot, column.name) for column in Robot.__table__.c}
            publish = functools.partial(events.publish, session)
            trip_id = dispatch.start_trip(
                connection, row, delivery, view=view, now=now, publish=publish
            )
            session.expire(robot)  # its row changed under the ORM
            return session.get(Trip, trip_id, options=[selectinload(Trip.legs)])
        candidates = [c for c in candidates if c.id != chosen]
    return None


def dispatch_queue(*, session: Session, view: MapView, now: datetime) -> int:
    """Assigns queued deliveries to idle robots at once (after a submission); returns how many.
    Its stream messages go out with the session's commit, unless it fails."""
    session.flush()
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


def start_leg(
    *, session: Session, trip: Trip, leg: Leg, robot: Robot, view: MapView, now: datetime
) -> None:
    """Starts a leg from where the robot is; a robot already at the leg's dock arrives at once."""
    leg.status, leg.started_at = "active", now
    robot.watch_state = leg.kind == "pickup"  # its first move makes the delivery `picking_up`
    if robot.last_beacon is not None:
        leg.route = view.topology.route(robot.last_beacon, leg.to_node)
    events.log(
        session,
        at=now,
        source="server",
        kind="leg_started",
        robot_id=robot.id,
        delivery_id=trip.delivery_id,
        trip_id=trip.id,
        data={"kind": leg.kind, "to": leg.to_node, "route": leg.route},
    )
    if robot.last_beacon == leg.to_node:
        arrive(session=session, trip=trip, now=now)
    else:
        publish_trip(session, trip)


def mark_moving(*, session: Session, trip: Trip, now: datetime) -> None:
    """The robot set off on its pickup leg: the delivery is being picked up."""
    delivery = session.get(Delivery, trip.delivery_id)
    if delivery is not None and delivery.status == "assigned":
        set_delivery_status(session, delivery, "picking_up", now=now)
    robot = session.get(Robot, trip.robot_id)
    if robot is not None and current_leg(trip) is not None and current_leg(trip).status == "active":
        robot.watch_state = False


def arrive(*, session: Session, trip: Trip, now: datetime) -> None:
    """The robot docked at its leg's destination: wait for loading or receipt, or end the trip."""
    leg = current_leg(trip)
    robot = session.get(Robot, trip.robot_id)
    leg.status, leg.arrived_at = "arrived", now
    robot.docked, robot.last_beacon, robot.watch_state = True, leg.to_node, False
    delivery = session.get(Delivery, trip.delivery_id)
    if leg.kind == "pickup":
        mark_moving(session=session, trip=trip, now=now)
        set_delivery_status(session, delivery, "awaiting_load", now=now)
    elif leg.kind == "delivery":
        set_delivery_status(session, delivery, "awaiting_receipt", now=now)
    else:
        leg.status, leg.done_at = "done", now
        finish(session=session, trip=trip, now=now, status="done")
        return
    publish_trip(session, trip)


def loaded(*, session: Session, trip: Trip, now: datetime, view: MapView, source: str) -> None:
    """The mail is aboard: the pickup leg ends and the delivery leg starts."""
    pickup, delivery_leg = trip.legs[0], trip.legs[1]
    pickup.status, pickup.done_at = "done", now
    delivery = session.get(Delivery, trip.delivery_id)
    set_delivery_status(session, delivery, "delivering", now=now, source=source)
    robot = session.get(Robot, trip.robot_id)
    start_leg(session=session, trip=trip, leg=delivery_leg, robot=robot, view=view, now=now)


def received(
    *, session: Session, trip: Trip, now: datetime, settings: Settings, view: MapView, source: str
) -> None:
    """The recipient has the mail: the delivery is done; the robot goes home or stays idle."""
    leg = trip.legs[1]
    leg.status, leg.done_at = "done", now
    delivery = session.get(Delivery, trip.delivery_id)
    set_delivery_status(session, delivery, "delivered", now=now, source=source)
    robot = session.get(Robot, trip.robot_id)
    if settings.return_to_dock and robot.home and robot.home != leg.to_node:
        home = Leg(seq=2, kind="return", to_node=robot.home, status="pending")
        trip.legs.append(home)
        start_leg(session=session, trip=trip, leg=home, robot=robot, view=view, now=now)
    else:
        finish(session=session, trip=trip, now=now, status="done")


def apply_dwell(
    *, session: Session, trip: Trip, now: datetime, settings: Settings, view: MapView
) -> None:
    """In simulation, confirms loading or receipt once the configured dwell has passed."""
    leg = current_leg(trip)
    if leg is None or leg.status != "arrived" or leg.arrived_at is None:
        return
    dwell = settings.load_dwell_s if leg.kind == "pickup" else settings.receipt_dwell_s
    if dwell is None or now < leg.arrived_at + timedelta(seconds=dwell):
        return
    if leg.kind == "pickup":
        loaded(session=session, trip=trip, now=now, view=view, source="server")
    else:
        received(session=session, trip=trip, now=now, settings=settings, view=view, source="server")


def finish(
    *, session: Session, trip: Trip, now: datetime, status: str, reason: str | None = None
) -> None:
    """Ends a trip (done or aborted); its robot is free again."""
    trip.status, trip.ended_at, trip.reason = status, now, reason
    robot = session.get(Robot, trip.robot_id)
    if robot is not None and robot.trip_id == trip.id:
        robot.trip_id, robot.watch_state = None, False
        publish_robot(session, robot)
    events.log(
        session,
        at=now,
        source="server",
        kind=f"trip_{status}",
        robot_id=trip.robot_id,
        delivery_id=trip.delivery_id,
        trip_id=trip.id,
        data={"reason": reason},
    )
    publish_trip(session, trip)


def abort(*, session: Session, trip: Trip, now: datetime, reason: str) -> None:
    """Aborts a trip before its end; the caller decides what becomes of the delivery."""
    finish(session=session, trip=trip, now=now, status="aborted", reason=reason)


def requeue(*, session: Session, delivery: Delivery, now: datetime, reason: str) -> None:
    """Puts undelivered mail back in the queue, with the reason."""
    delivery.robot_id, delivery.trip_id = None, None
    set_delivery_status(session, delivery, "queued", now=now, reason=reason)


def current_trip(session: Session, robot: Robot) -> Trip | None:
    """The robot's trip under way, if any."""
    if robot.trip_id is None:
        return None
    return session.get(Trip, robot.trip_id, options=[selectinload(Trip.legs)])


def current_leg(trip: Trip) -> Leg | None:
    """The leg started and not yet done."""
    return next((leg for leg in trip.legs if leg.status not in ("pending", "done")), None)


def _start_answer(trip: Trip, leg: Leg) -> TripStart:
    return TripStart(trip_id=str(trip.id), leg=LegInfo(kind=leg.kind, to=leg.to_node))
