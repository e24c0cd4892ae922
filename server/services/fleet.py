"""The periodic sweep: robots that went silent go offline, dwells at docks run out."""

from __future__ import annotations

from datetime import datetime, timedelta

from sqlalchemy import select
from sqlalchemy.orm import Session, selectinload

from server.models import Delivery, Leg, Robot, Trip
from server.services import events, trips
from server.services.maps import MapView
from server.services.status import publish_robot
from server.settings import Settings


def sweep(*, session: Session, now: datetime, settings: Settings, view: MapView | None) -> int:
    """Runs both checks and commits; returns how many robots went offline."""
    gone = mark_offline(session=session, now=now, timeout_s=settings.heartbeat_timeout_s)
    if view is not None:
        end_dwells(session=session, now=now, settings=settings, view=view)
    session.commit()
    return gone


def mark_offline(*, session: Session, now: datetime, timeout_s: float) -> int:
    """Marks robots silent for longer than the timeout offline and requeues their mail."""
    cutoff = now - timedelta(seconds=timeout_s)
    silent = list(
        session.scalars(
            select(Robot)
            .where(Robot.online.is_(True), Robot.last_seen_at < cutoff)
            .with_for_update(skip_locked=True)
        )
    )
    for robot in silent:
        _take_offline(session, robot, now, timeout_s)
    return len(silent)


def _take_offline(session: Session, robot: Robot, now: datetime, timeout_s: float) -> None:
    robot.online = False
    events.log(
        session,
        at=now,
        source="server",
        kind="robot_offline",
        robot_id=robot.id,
        data={"last_seen_at": robot.last_seen_at.isoformat(), "timeout_s": timeout_s},
    )
    trip = trips.current_trip(session, robot)
    if trip is not None:
        reason = f"robot {robot.name} went offline (no heartbeat for {timeout_s:g} s)"
        trips.abort(session=session, trip=trip, now=now, reason=reason)
        delivery = session.get(Delivery, trip.delivery_id)
        if delivery is not None and delivery.status not in ("delivered", "cancelled", "failed"):
            trips.requeue(session=session, delivery=delivery, now=now, reason=reason)
    publish_robot(session, robot)


def end_dwells(*, session: Session, now: datetime, settings: Settings, view: MapView) -> None:
    """Confirms loading or receipt for robots whose dwell at a dock has run out."""
    for kind, dwell in (("pickup", settings.load_dwell_s), ("delivery", settings.receipt_dwell_s)):
        if dwell is None:
            continue
        due = session.scalars(
            select(Trip)
            .join(Leg, Leg.trip_id == Trip.id)
            .where(
                Trip.status == "active",
                Leg.status == "arrived",
                Leg.kind == kind,
                Leg.arrived_at <= now - timedelta(seconds=dwell),
            )
            .options(selectinload(Trip.legs))
        )
        for trip in list(due):
            trips.apply_dwell(session=session, trip=trip, now=now, settings=settings, view=view)
