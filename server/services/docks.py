"""The dock rule applied (`server/domain/docks.py`): a robot's next leg starts once its dock is
free, else the robot waits docked and is told which dock it waits for; a robot in the way (idle
at a dock another waits for, or waiting in a ring) is sent to the nearest free dock first."""

from __future__ import annotations

import functools
from collections.abc import Iterable
from datetime import datetime
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

from sqlalchemy.engine import Connection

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
from server.protocol import DockWait, LegInfo, TripNone, TripStart
from server.services import events, trips
from server.services.maps import MapView
from server.services.trip_change import TripChange
from server.settings import Settings
from server.store import docks as store
from server.store import trips as trip_rows
from server.store.robots import Row

if TYPE_CHECKING:
    from server.services.robot_calls import Batch

REPOSITION = "reposition"  # the kind of a leg that only moves a robot out of the way


def fleet_holds(connection: Connection, view: MapView) -> tuple[list[Place], Holds]:
    """The online robots as the rule sees them, and the docks they hold."""
    places = store.places(connection)
    return places, holders(places, docks_of(view.topology.nodes))


def batch_fleet(batch: Batch) -> tuple[list[Place], Holds]:
    """`fleet_holds` as a batch of robot calls sees it: its robots' state written first, read
    once for the batch's many waiting robots, again after a trip of the batch changes
    (`trips.change` forgets it)."""
    if batch.fleet is None:
        batch.write_robots()
        batch.fleet = fleet_holds(batch.connection, batch.view)
    return batch.fleet


def pickup_rule(holds: Holds, idle: Iterable[Any]) -> PickupRule:
    """The dock rule for one matching of queued deliveries with these idle robots."""
    return PickupRule(holds, (robot.id for robot in idle))


def go_on(
    *, batch: Batch, robot: Row, trip: Any, now: datetime, settings: Settings
) -> TripStart | TripNone:
    """A trip with no leg under way: its next leg starts if no other robot holds its dock;
    else the robot waits docked (moving to a free dock first if it waits in a ring)."""
    waiting = next((leg for leg in trip.legs if leg.status == "pending"), None)
    if waiting is None:
        return TripNone(retry_after_s=settings.retry_after_s)
    view = batch.view
    places, holds = batch_fleet(batch)
    if free_for(waiting.to_node, robot["id"], holds):
        trips.change(batch, robot, lambda c: c.start_leg(waiting, view), now)
    elif must_make_way(robot["id"], places, holds):
        dock = refuge(robot["last_beacon"], holds, places, _all(view), view.topology.distance)
        if dock is not None:
            trips.change(batch, robot, lambda c: _reposition(c, dock, view), now)
    leg = current_leg(trip)
    if is_under_way(leg):
        return TripStart(trip_id=str(trip.id), leg=LegInfo(kind=leg.kind, to=leg.to_node))
    wait = DockWait(dock=waiting.to_node, kind=waiting.kind, trip_id=str(trip.id))
    return TripNone(retry_after_s=settings.retry_after_s, wait=wait)


def make_way(*, batch: Batch, robot: Row, now: datetime) -> Any:
    """An idle robot at a dock another robot waits for: a trip with no delivery to the nearest
    free dock, its repositioning leg started (None when it is not in the way, or no dock is
    free)."""
    here, view, connection = robot["last_beacon"], batch.view, batch.connection
    if here not in _all(view):
        return None
    if not store.pending_to(connection, here, robot["id"]):
        return None
    places, holds = batch_fleet(batch)
    dock = refuge(here, holds, places, _all(view), view.topology.distance)
    if dock is None or not must_make_way(robot["id"], places, holds):
        return None
    values = {"robot_id": robot["id"], "delivery_id": None, "status": "active"}
    trip_id = trip_rows.create(connection, {**values, "created_at": now})
    trip = SimpleNamespace(id=trip_id, **values, reason=None, created_at=now, ended_at=None,
                           legs=[])  # fmt: skip
    robot["trip_id"], batch.trips[trip_id], batch.fleet = trip_id, trip, None
    change = TripChange(connection, robot, None, trip, now=now,
                        publish=functools.partial(events.publish, batch.session),
                        log=functools.partial(events.log_entries, batch.session))  # fmt: skip
    _reposition(change, dock, view)
    change.publish_robot()
    change.store()
    return trip


def _reposition(change: TripChange, dock: str, view: MapView) -> None:
    """Adds a repositioning leg to `dock` to the trip and starts it (a pending leg waits)."""
    leg = trip_rows.new_leg(change.trip.id, len(change.trip.legs), REPOSITION, dock)
    change.trip.legs.append(leg)
    change.log("making_way", {"from": change.robot["last_beacon"], "to": dock})
    change.start_leg(leg, view)


def _all(view: MapView) -> set[str]:
    return docks_of(view.topology.nodes)
