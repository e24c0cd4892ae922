"""A trip's life: its rows (the trip and its legs, its robot, its delivery and the delivery's
steps), changed in memory by the transitions of a trip (a leg started, a robot arrived, mail
loaded or received, the trip ended or failed, the mail requeued), then written back by the
store in a few statements with their log entries; the stream messages go to `publish` as
they happen. This is the one implementation of those transitions, for every caller: a batch
of robot calls hands it the rows it holds, the staff's and the sweep's calls load them.

The caller holds the robot's row (every writer locks it first, then its trip's rows)."""

from __future__ import annotations

from collections.abc import Callable
from datetime import datetime
from types import SimpleNamespace
from typing import Any

from sqlalchemy.engine import Connection

from server.domain.docks import free_for, holders
from server.domain.trip import current_leg, dwell_over
from server.schemas import delivery_read, robot_row_message, trip_read
from server.services.maps import MapView
from server.services.status import status_change
from server.settings import Settings
from server.store import deliveries as delivery_rows
from server.store import docks as dock_rows
from server.store import events as log_rows
from server.store import robots as robot_rows
from server.store import trips as trip_rows

Publish = Callable[[str, dict[str, Any]], None]  # a stream message queued for after commit
Log = Callable[[list[dict[str, Any]]], None]  # log entries handed to the caller's log


class TripChange:
    """One trip's rows, changed in memory, then stored (`store`) in one go."""

    def __init__(
        self, connection: Connection, robot: dict, delivery: dict, trip: Any, *, now,
        publish: Publish, log: Log | None = None,
    ) -> None:  # fmt: skip
        """`log` takes the entries when they are stored (else they are written at once)."""
        self.connection, self.robot, self.delivery, self.trip = connection, robot, delivery, trip
        self.now, self.publish, self.log_to = now, publish, log
        self.ended = False  # the trip's own row changes only when it ends
        self._steps: list[dict[str, Any]] | None = None  # read when a status first changes
        self.new_steps: list[dict[str, Any]] = []
        self.entries: list[dict[str, Any]] = []

    @classmethod
    def load(cls, connection: Connection, trip_id: int, *, now: datetime, publish: Publish):
        """The trip's rows as stored now (its robot's row locked by the caller)."""
        trip = trip_rows.load(connection, {trip_id})[trip_id]
        robot = robot_rows.lock(connection, {trip.robot_id})[trip.robot_id]
        delivery = delivery_rows.row(connection, trip.delivery_id) if trip.delivery_id else None
        return cls(connection, robot, delivery, trip, now=now, publish=publish)

    @classmethod
    def create(
        cls, connection: Connection, robot: dict, delivery: dict, *, view: MapView, now,
        publish: Publish, log: Log | None = None,
    ):  # fmt: skip
        """A new trip of the robot (idle, locked) for the delivery (claimed): its pickup and
        delivery legs pending, the robot and the delivery assigned to it (in memory)."""
        values = {"robot_id": robot["id"], "delivery_id": delivery["id"], "status": "active"}
        trip_id = trip_rows.create(connection, {**values, "created_at": now})
        legs = [
            trip_rows.new_leg(trip_id, 0, "pickup", view.buildings[delivery["pickup"]]),
            trip_rows.new_leg(trip_id, 1, "delivery", view.buildings[delivery["destination"]]),
        ]
        trip = SimpleNamespace(
            id=trip_id, **values, reason=None, created_at=now, ended_at=None, legs=legs
        )
        robot["trip_id"] = trip_id
        delivery.update(robot_id=robot["id"], trip_id=trip_id)
        return cls(connection, robot, delivery, trip, now=now, publish=publish, log=log)

    # -- the transitions (as the trip's statuses in docs/protocol.md) --

    def current_leg(self) -> Any:
        """The leg started and not yet done."""
        return current_leg(self.trip)

    def start_leg(self, leg: Any, view: MapView) -> None:
        """Starts a leg from where the robot is; a robot already at its dock arrives at once.
        A leg to a dock another robot holds waits, pending (`server/services/docks.py`)."""
        dock_rows.lock_leg_starts(self.connection)
        holds = holders(dock_rows.places(self.connection), {leg.to_node})
        if not free_for(leg.to_node, self.robot["id"], holds):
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
        if self.delivery is not None and self.delivery["status"] == "assigned":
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
            seq = len(self.trip.legs)  # after a repositioning leg, if the trip had one
            self.trip.legs.append(trip_rows.new_leg(self.trip.id, seq, "return", home))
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

    def fail(self, reason: str) -> None:
        """A leg that can no longer be driven: the trip is aborted and the delivery fails."""
        self.finish("aborted", reason)
        if self.delivery is not None:  # a repositioning trip carries none
            self.delivery_status("failed", reason)

    def requeue(self, reason: str) -> None:
        """Puts undelivered mail back in the queue, with the reason (its robot is gone)."""
        self.delivery.update(robot_id=None, trip_id=None)
        self.delivery_status("queued", reason)

    def finish(self, status: str, reason: str | None = None) -> None:
        """Ends the trip (done or aborted); its robot is free again."""
        self.trip.status, self.trip.ended_at, self.trip.reason = status, self.now, reason
        self.ended = True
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
            self._steps = delivery_rows.steps(self.connection, delivery["id"])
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
        trip_rows.write(self.connection, self.trip, ended=self.ended)
        robot_rows.set_trip(self.connection, self.robot)
        if self.delivery is not None:  # a repositioning trip carries none
            delivery_rows.write(self.connection, self.delivery, self.new_steps)
        if self.log_to is not None:
            self.log_to(self.entries)
        else:
            log_rows.append(self.connection, self.entries)
        self.new_steps, self.entries = [], []
