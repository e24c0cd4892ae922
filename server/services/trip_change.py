"""A trip's life in plain statements: its rows (the trip and its legs, its robot, its delivery
and the delivery's steps) read in a few queries, changed in memory by the transitions of a trip
(a leg started, a robot arrived, mail loaded or received, the trip ended), and written back in
a few statements with their log entries; the stream messages go to `publish` as they happen.

This is the one implementation of those transitions: the ORM services (`trips.py`) call it
after flushing their own changes and expire what it changed (a few statements per transition,
not the ORM's unit of work, so that it holds the database only briefly).

The caller holds the robot's row (every robot call locks it first, then its trip's rows)."""

from __future__ import annotations

from collections.abc import Callable
from datetime import datetime
from types import SimpleNamespace
from typing import Any

from sqlalchemy import bindparam, insert, select, update
from sqlalchemy.engine import Connection

from server.domain.trip import current_leg, dwell_over
from server.models import Delivery, DeliveryStep, Event, Leg, Robot, Trip
from server.schemas import delivery_read, robot_row_message, trip_read
from server.services.maps import MapView
from server.services.status import status_change
from server.settings import Settings
from server.store import docks

Publish = Callable[[str, dict[str, Any]], None]  # a stream message queued for after commit

_ROBOTS, _DELIVERIES, _STEPS = Robot.__table__, Delivery.__table__, DeliveryStep.__table__
_TRIPS, _LEGS, _EVENTS = Trip.__table__, Leg.__table__, Event.__table__
_LEG_FIELDS = ("status", "route", "started_at", "arrived_at", "done_at")
_ROBOT_FIELDS = ("trip_id", "docked", "last_beacon")
_DELIVERY_FIELDS = ("status", "updated_at", "reason", "robot_id", "trip_id")
_TRIP_FIELDS = ("status", "ended_at", "reason")
_UPDATE_LEG = (
    update(_LEGS)
    .where(_LEGS.c.id == bindparam("p_id"))
    .values({name: bindparam(f"p_{name}", type_=_LEGS.c[name].type) for name in _LEG_FIELDS})
)


class TripChange:
    """One trip's rows, changed in memory, then stored (`store`) in one go."""

    def __init__(
        self, connection: Connection, robot: dict, delivery: dict, trip: Any, *, now, publish
    ) -> None:
        self.connection, self.robot, self.delivery, self.trip = connection, robot, delivery, trip
        self.now, self.publish = now, publish
        self._steps: list[dict[str, Any]] | None = None  # read when a status first changes
        self.new_steps: list[dict[str, Any]] = []
        self.entries: list[dict[str, Any]] = []

    @classmethod
    def load(cls, connection: Connection, trip_id: int, *, now: datetime, publish: Publish):
        """The trip's rows as stored now."""
        trip = SimpleNamespace(**_row(connection, _TRIPS, trip_id))
        legs = connection.execute(
            select(_LEGS).where(_LEGS.c.trip_id == trip_id).order_by(_LEGS.c.seq)
        ).mappings()
        trip.legs = [SimpleNamespace(**leg) for leg in legs]
        robot = _row(connection, _ROBOTS, trip.robot_id)
        delivery = _row(connection, _DELIVERIES, trip.delivery_id) if trip.delivery_id else None
        return cls(connection, robot, delivery, trip, now=now, publish=publish)

    @classmethod
    def create(
        cls, connection: Connection, robot: dict, delivery: dict, *, view: MapView, now, publish
    ):
        """A new trip of the robot (idle, locked) for the delivery (claimed): its pickup and
        delivery legs pending, the robot and the delivery assigned to it (in memory)."""
        values = {"robot_id": robot["id"], "delivery_id": delivery["id"], "status": "active"}
        trip_id = connection.execute(
            insert(_TRIPS).values(**values, created_at=now).returning(_TRIPS.c.id)
        ).scalar_one()
        legs = [
            _leg(trip_id, 0, "pickup", view.buildings[delivery["pickup"]]),
            _leg(trip_id, 1, "delivery", view.buildings[delivery["destination"]]),
        ]
        trip = SimpleNamespace(
            id=trip_id, **values, reason=None, created_at=now, ended_at=None, legs=legs
        )
        robot["trip_id"] = trip_id
        delivery.update(robot_id=robot["id"], trip_id=trip_id)
        return cls(connection, robot, delivery, trip, now=now, publish=publish)

    # -- the transitions (as the trip's statuses in docs/protocol.md) --

    def current_leg(self) -> Any:
        """The leg started and not yet done."""
        return current_leg(self.trip)

    def start_leg(self, leg: Any, view: MapView) -> None:
        """Starts a leg from where the robot is; a robot already at its dock arrives at once.
        A leg to a dock another robot holds waits, pending (`server/services/docks.py`)."""
        if docks.held_by_others(self.connection, leg.to_node, self.robot["id"]):
            self.log("leg_waiting", {"kind": leg.kind, "to": leg.to_node, "reason": "dock held"})
            return self.publish_trip()
        leg.status, leg.started_at = "active", self.now
        here = self.robot["last_beacon"]
        if here is not None:
            leg.route = view.topology.route(here, leg.to_node)
        self.log("leg_started", {"kind": leg.kind, "to": leg.to_node, "route": leg.route})
        if here == leg.to_node:
            self.arrive()
        else:
            self.publish_trip()

    def mark_moving(self) -> None:
        """The robot set off on its pickup leg: the delivery is being picked up."""
        if self.delivery["status"] == "assigned":
            self.delivery_status("picking_up")

    def arrive(self) -> None:
        """The robot docked at its leg's destination: it waits for loading or receipt, or
        (back home) the trip ends."""
        leg = self.current_leg()
        leg.status, leg.arrived_at = "arrived", self.now
        self.robot.update(docked=True, last_beacon=leg.to_node)
        if leg.kind == "pickup":
            self.mark_moving()
            self.delivery_status("awaiting_load")
        elif leg.kind == "delivery":
            self.delivery_status("awaiting_receipt")
        else:
            leg.status, leg.done_at = "done", self.now
            if not any(later.status == "pending" for later in self.trip.legs):
                self.finish("done")
                return
        self.publish_trip()

    def loaded(self, view: MapView, source: str) -> None:
        """The mail is aboard: the pickup leg ends and the delivery leg starts."""
        pickup, delivery_leg = self.trip.legs[0], self.trip.legs[1]
        pickup.status, pickup.done_at = "done", self.now
        self.delivery_status("delivering", source=source)
        self.start_leg(delivery_leg, view)

    def received(self, view: MapView, settings: Settings, source: str) -> None:
        """The recipient has the mail: the delivery is done; the robot goes home or stays."""
        leg = self.trip.legs[1]
        leg.status, leg.done_at = "done", self.now
        self.delivery_status("delivered", source=source)
        home = self.robot["home"]
        if settings.return_to_dock and home and home != leg.to_node:
            self.trip.legs.append(_leg(self.trip.id, len(self.trip.legs), "return", home))
            self.start_leg(self.trip.legs[-1], view)
        else:
            self.finish("done")

    def apply_dwell(self, view: MapView, settings: Settings) -> None:
        """In simulation, confirms loading or receipt once the configured dwell has passed."""
        leg = self.current_leg()
        if not dwell_over(leg, self.now, settings.load_dwell_s, settings.receipt_dwell_s):
            return
        if leg.kind == "pickup":
            self.loaded(view, source="server")
        else:
            self.received(view, settings, source="server")

    def finish(self, status: str, reason: str | None = None) -> None:
        """Ends the trip (done or aborted); its robot is free again."""
        self.trip.status, self.trip.ended_at, self.trip.reason = status, self.now, reason
        if self.robot["trip_id"] == self.trip.id:
            self.robot["trip_id"] = None
            self.publish_robot()
        self.log(f"trip_{status}", {"reason": reason}, robot_id=self.trip.robot_id)
        self.publish_trip()

    def delivery_status(self, status: str, reason: str | None = None, source="server") -> None:
        """As `status.set_delivery_status`: the status, its step, its log entry, its message."""
        delivery = self.delivery
        delivery.update(status_change(status, reason, self.now))
        step = {"status": status, "at": self.now, "reason": reason}
        if self._steps is None:
            self._steps = _steps(self.connection, delivery["id"])
        self._steps.append(step)
        self.new_steps.append({**step, "delivery_id": delivery["id"]})
        self.log(
            f"delivery_{status}",
            {"reason": reason},
            source=source,
            robot_id=delivery["robot_id"],
            trip_id=delivery["trip_id"],
        )
        view = SimpleNamespace(**delivery, steps=[SimpleNamespace(**s) for s in self._steps])
        self.publish("delivery", delivery_read(view).model_dump(mode="json"))

    # -- the log, the stream, the database --

    def log(self, kind: str, data: dict, *, source: str = "server", **ids: Any) -> None:
        """A log entry (about the robot, the delivery and the trip, unless `ids` say)."""
        entry = {
            "robot_id": self.robot["id"],
            "delivery_id": self.delivery["id"] if self.delivery else None,
            "trip_id": self.trip.id,
            **ids,
        }
        self.entries.append({"at": self.now, "source": source, "kind": kind, **entry, "data": data})

    def publish_trip(self) -> None:
        self.publish("trip", trip_read(self.trip).model_dump(mode="json"))

    def publish_robot(self) -> None:
        self.publish("robot", robot_row_message(self.robot))

    def store(self) -> None:
        """Writes the legs, the trip, the robot, the delivery, its new steps and the log."""
        run = self.connection.execute
        new = [vars(leg) for leg in self.trip.legs if getattr(leg, "id", None) is None]
        old = [leg for leg in self.trip.legs if getattr(leg, "id", None) is not None]
        if new:
            run(insert(_LEGS), [{k: v for k, v in leg.items() if k != "id"} for leg in new])
        if old:
            run(_UPDATE_LEG, [_params(vars(leg), ("id", *_LEG_FIELDS)) for leg in old])
        run(_set(_TRIPS, self.trip.id, {k: getattr(self.trip, k) for k in _TRIP_FIELDS}))
        run(_set(_ROBOTS, self.robot["id"], {k: self.robot[k] for k in _ROBOT_FIELDS}))
        if self.delivery is not None:  # a repositioning trip carries none
            delivery = self.delivery
            run(_set(_DELIVERIES, delivery["id"], {k: delivery[k] for k in _DELIVERY_FIELDS}))
        if self.new_steps:
            run(insert(_STEPS), self.new_steps)
        if self.entries:
            run(insert(_EVENTS), self.entries)
        self.new_steps, self.entries = [], []


def _row(connection: Connection, table: Any, row_id: int) -> dict[str, Any]:
    return dict(connection.execute(select(table).where(table.c.id == row_id)).mappings().one())


def _steps(connection: Connection, delivery_id: int) -> list[dict[str, Any]]:
    rows = connection.execute(
        select(_STEPS.c.status, _STEPS.c.at, _STEPS.c.reason)
        .where(_STEPS.c.delivery_id == delivery_id)
        .order_by(_STEPS.c.id)
    )
    return [dict(row) for row in rows.mappings()]


def _leg(trip_id: int, seq: int, kind: str, node: str) -> SimpleNamespace:
    """A new leg, pending (no id until stored)."""
    return SimpleNamespace(
        id=None,
        trip_id=trip_id,
        seq=seq,
        kind=kind,
        to_node=node,
        status="pending",
        route=None,
        started_at=None,
        arrived_at=None,
        done_at=None,
    )


def _set(table: Any, row_id: int, values: dict[str, Any]) -> Any:
    return update(table).where(table.c.id == row_id).values(**values)


def _params(values: dict[str, Any], names: tuple[str, ...]) -> dict[str, Any]:
    return {f"p_{name}": values[name] for name in names}
