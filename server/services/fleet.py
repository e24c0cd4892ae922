"""The periodic sweep: robots that went silent go offline, dwells at docks run out."""

from __future__ import annotations

import functools
from datetime import datetime, timedelta
from typing import Any

from sqlalchemy import select
from sqlalchemy.orm import Session

from server.models import Delivery, Leg, Robot, Trip
from server.services import events, staff, trips
from server.services.maps import MapView
from server.services.status import publish_robot
from server.services.trip_change import TripChange
from server.settings import Settings


def sweep(*, session: Session, now: datetime, settings: Settings, view: MapView | None) -> int:
    """Runs the checks (offline robots, dwells) and purges expired sessions, committing each;
    returns how many robots went offline."""
    gone = mark_offline(session=session, now=now, timeout_s=settings.heartbeat_timeout_s)
    session.commit()
    staff.purge_expired_sessions(session=session, now=now)
    session.commit()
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
        delivery = session.get(Delivery, trip.delivery_id) if trip.delivery_id else None
        if delivery is not None and delivery.status not in ("delivered", "cancelled", "failed"):
            trips.requeue(session=session, delivery=delivery, now=now, reason=reason)
    publish_robot(session, robot)


def end_dwells(*, session: Session, now: datetime, settings: Settings, view: MapView) -> None:
    """Confirms loading or receipt for robots whose dwell at a dock has run out.

    Each robot is locked before its trip is read or changed, as every robot call does (robot
    first, then its legs), skipping robots locked by their own calls, which apply the dwell
    themselves: taking the locks in another order deadlocks against those calls. Each trip is
    committed on its own, so the sweep never holds the database (SQLite's one connection, the
    robots' rows) for more than one trip at a time."""
    connection = session.connection()
    publish = functools.partial(events.publish, session)
    for kind, dwell in (("pickup", settings.load_dwell_s), ("delivery", settings.receipt_dwell_s)):
        if dwell is None:
            continue
        for trip_id, robot_id in _due(session, kind, now - timedelta(seconds=dwell)):
            if _lock_robot(connection, robot_id):
                change = TripChange.load(connection, trip_id, now=now, publish=publish)
                change.apply_dwell(view, settings)
                if change.entries:  # the robot's own call may have applied it meanwhile
                    change.store()
            session.commit()
            connection = session.connection()


def _due(session: Session, kind: str, arrived_by: datetime) -> list[tuple[int, int]]:
    """(trip, robot) of the active trips whose `kind` leg has waited at its dock long enough."""
    rows = session.execute(
        select(Trip.id, Trip.robot_id)
        .join(Leg, Leg.trip_id == Trip.id)
        .where(
            Trip.status == "active",
            Leg.status == "arrived",
            Leg.kind == kind,
            Leg.arrived_at <= arrived_by,
        )
    )
    return [(trip_id, robot_id) for trip_id, robot_id in rows]


def _lock_robot(connection: Any, robot_id: int) -> bool:
    """Whether the robot's row is now locked for this transaction (False if another holds it)."""
    found = connection.execute(
        select(Robot.id).where(Robot.id == robot_id).with_for_update(skip_locked=True)
    )
    return found.first() is not None
