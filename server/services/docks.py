"""The dock rule applied (`server/domain/docks.py`): a robot's next leg starts once its dock is
free, else the robot waits docked and is told which dock it waits for; a robot in the way (idle
at a dock another waits for, or waiting in a ring) is sent to the nearest free dock first."""

from __future__ import annotations

import functools
from collections.abc import Iterable
from datetime import datetime
from types import SimpleNamespace
from typing import Any

from sqlalchemy.engine import Connection
from sqlalchemy.orm import Session, selectinload

from server.domain.docks import (
    Holds,
    PickupRule,
    Place,
    docks_of,
    free_for,
    holders,
    must_make_way,
    refuge,
)
from server.domain.trip import current_leg, is_under_way
from server.models import Robot, Trip
from server.protocol import DockWait, LegInfo, TripNone, TripStart
from server.services import events, trips
from server.services.maps import MapView
from server.services.trip_change import TripChange, _leg
from server.settings import Settings
from server.store import docks as store

REPOSITION = "reposition"  # the kind of a leg that only moves a robot out of the way


def fleet_holds(connection: Connection, view: MapView) -> tuple[list[Place], Holds]:
    """The online robots as the rule sees them, and the docks they hold."""
    places = store.places(connection)
    return places, holders(places, docks_of(view.topology.nodes))


def pickup_rule(connection: Connection, view: MapView, idle: Iterable[Any]) -> PickupRule:
    """The dock rule for one matching of queued deliveries with these idle robots."""
    _places, holds = fleet_holds(connection, view)
    return PickupRule(holds, (robot.id for robot in idle))


def go_on(
    *, session: Session, robot: Robot, trip: Trip, view: MapView, now: datetime, settings: Settings
) -> TripStart | TripNone:
    """A trip with no leg under way: its next leg starts if no other robot holds its dock;
    else the robot waits docked (moving to a free dock first if it waits in a ring)."""
    waiting = next((leg for leg in trip.legs if leg.status == "pending"), None)
    if waiting is None:
        return TripNone(retry_after_s=settings.retry_after_s)
    events.flush(session)
    places, holds = fleet_holds(session.connection(), view)
    if free_for(waiting.to_node, robot.id, holds):
        trips._change(session, trip, now, lambda c: c.start_leg(_same(c, waiting.id), view))
    elif must_make_way(robot.id, places, holds):
        dock = refuge(robot.last_beacon, holds, places, _all(view), view.topology.distance)
        if dock is not None:
            trips._change(session, trip, now, lambda c: _reposition(c, dock, view))
    leg = current_leg(trip)
    if is_under_way(leg):
        return TripStart(trip_id=str(trip.id), leg=LegInfo(kind=leg.kind, to=leg.to_node))
    wait = DockWait(dock=waiting.to_node, kind=waiting.kind, trip_id=str(trip.id))
    return TripNone(retry_after_s=settings.retry_after_s, wait=wait)


def make_way(*, session: Session, robot: Robot, view: MapView, now: datetime) -> Trip | None:
    """An idle robot at a dock another robot waits for: a trip with no delivery to the nearest
    free dock, its repositioning leg started (None when it is not in the way, or no dock is
    free)."""
    here = robot.last_beacon
    if here not in _all(view):
        return None
    events.flush(session)
    connection = session.connection()
    if not store.pending_to(connection, here, robot.id):
        return None
    places, holds = fleet_holds(connection, view)
    dock = refuge(here, holds, places, _all(view), view.topology.distance)
    if dock is None or not must_make_way(robot.id, places, holds):
        return None
    row = {column.name: getattr(robot, column.name) for column in Robot.__table__.c}
    trip_id = store.insert_trip(connection, robot.id, now)
    trip = SimpleNamespace(
        id=trip_id,
        robot_id=robot.id,
        delivery_id=None,
        status="active",
        reason=None,
        created_at=now,
        ended_at=None,
        legs=[],
    )
    row["trip_id"] = trip_id
    publish = functools.partial(events.publish, session)
    change = TripChange(connection, row, None, trip, now=now, publish=publish)
    _reposition(change, dock, view)
    change.publish_robot()
    change.store()
    session.expire(robot)  # its row changed under the ORM
    return session.get(Trip, trip_id, options=[selectinload(Trip.legs)])


def _reposition(change: TripChange, dock: str, view: MapView) -> None:
    """Adds a repositioning leg to `dock` to the trip and starts it (a pending leg waits)."""
    leg = _leg(change.trip.id, len(change.trip.legs), REPOSITION, dock)
    change.trip.legs.append(leg)
    change.log("making_way", {"from": change.robot["last_beacon"], "to": dock})
    change.start_leg(leg, view)


def _same(change: TripChange, leg_id: int) -> Any:
    return next(leg for leg in change.trip.legs if leg.id == leg_id)


def _all(view: MapView) -> set[str]:
    return docks_of(view.topology.nodes)
