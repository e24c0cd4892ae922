"""The periodic sweep: robots that went silent go offline, dwells at docks run out."""

from __future__ import annotations

import functools
from datetime import datetime, timedelta

from sqlalchemy.orm import Session

from server.schemas import robot_row_message
from server.services import events, staff
from server.services.maps import MapView
from server.services.trip_change import TripChange
from server.settings import Settings
from server.store import deliveries as delivery_rows
from server.store import robots as robot_rows
from server.store import trips as trip_rows

FINAL = ("delivered", "cancelled", "failed")  # a delivery's statuses that stay as they are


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
    connection = session.connection()
    silent = robot_rows.lock_silent(connection, now - timedelta(seconds=timeout_s))
    loaded = {robot["id"]: dict(robot) for robot in silent}
    trips = trip_rows.load(connection, {r["trip_id"] for r in silent if r["trip_id"]})
    carried = {trip.delivery_id for trip in trips.values() if trip.delivery_id is not None}
    deliveries = delivery_rows.rows(connection, carried)
    publish = functools.partial(events.publish, session)
    for robot in silent:
        robot["online"] = False
        events.log(session, at=now, source="server", kind="robot_offline", robot_id=robot["id"],
                   data={"last_seen_at": robot["last_seen_at"].isoformat(),
                         "timeout_s": timeout_s})  # fmt: skip
        trip = trips.get(robot["trip_id"])
        if trip is not None:
            reason = f"robot {robot['name']} went offline (no heartbeat for {timeout_s:g} s)"
            delivery = deliveries.get(trip.delivery_id)  # None: a repositioning trip
            change = TripChange(connection, robot, delivery, trip, now=now, publish=publish,
                                log=functools.partial(events.log_entries, session))  # fmt: skip
            change.finish("aborted", reason)
            if delivery is not None and delivery["status"] not in FINAL:
                change.requeue(reason)
            change.store()
        events.publish(session, "robot", robot_row_message(robot))
    robot_rows.write_state(connection, silent, loaded)
    return len(silent)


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
        for trip_id, robot_id in trip_rows.due_dwells(
            connection, kind, now - timedelta(seconds=dwell)
        ):
            if robot_rows.try_lock(connection, robot_id):
                change = TripChange.load(connection, trip_id, now=now, publish=publish)
                change.apply_dwell(view, settings)
                if change.entries:  # the robot's own call may have applied it meanwhile
                    change.store()
            session.commit()
            connection = session.connection()
