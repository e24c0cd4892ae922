"""Pydantic models of the staff API, and how rows become them."""

from __future__ import annotations

from collections.abc import Mapping
from datetime import datetime
from types import SimpleNamespace
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from server.models import Delivery, Leg, Robot, Trip
from server.protocol import FreeText, Name, bounded

DeliveryStatus = Literal[
    "queued",
    "assigned",
    "picking_up",
    "awaiting_load",
    "delivering",
    "awaiting_receipt",
    "delivered",
    "cancelled",
    "failed",
]
Priority = Literal["normal", "urgent"]


class _Body(BaseModel):
    model_config = ConfigDict(extra="forbid")


class DeliveryCreate(_Body):
    """A mail request as staff submit it."""

    sender: Name = Field(min_length=1, max_length=200)
    recipient: Name = Field(min_length=1, max_length=200)
    pickup: Name = Field(min_length=1, max_length=200)
    destination: Name = Field(min_length=1, max_length=200)
    priority: Priority = "normal"
    note: bounded(FreeText, 2000) | None = None


class EmptyBody(_Body):
    """A call that takes `{}`."""


class StepRead(BaseModel):
    """One status change."""

    status: DeliveryStatus
    at: datetime
    reason: str | None = None


class DeliveryRead(BaseModel):
    """A delivery with its status and the time of each step."""

    id: int
    sender: str
    recipient: str
    pickup: str
    destination: str
    priority: Priority
    note: str | None
    status: DeliveryStatus
    reason: str | None
    created_at: datetime
    updated_at: datetime
    robot_id: int | None
    trip_id: str | None
    timestamps: dict[str, datetime]  # the latest time of each status reached
    steps: list[StepRead]


class RobotCreate(_Body):
    """A new robot: its name and, optionally, the dock it lives at."""

    name: Name = Field(min_length=1, max_length=100, pattern=r"^[A-Za-z0-9_.\- ]+$")
    home: bounded(Name, 100) | None = None


class PoseRead(BaseModel):
    """A robot's stored pose estimate: metres east and north, yaw in radians from east."""

    x: float
    y: float
    yaw: float


class RobotRead(BaseModel):
    """A robot's latest state."""

    id: int
    name: str
    online: bool
    last_seen_at: datetime | None
    layer: str | None
    battery: float | None
    docked: bool
    last_beacon: str | None
    pose: PoseRead | None
    home: str | None
    trip_id: str | None
    state: Literal["offline", "idle", "busy"]


class RobotCreated(RobotRead):
    """A robot just created, with its token (shown this once)."""

    token: str


class LegRead(BaseModel):
    """One leg of a trip."""

    kind: str
    to: str
    status: str
    route: list[str] | None
    started_at: datetime | None
    arrived_at: datetime | None
    done_at: datetime | None


class TripRead(BaseModel):
    """A trip: its robot, its delivery and its legs."""

    id: str
    robot_id: int
    delivery_id: int | None = Field(description="None: a repositioning trip (no mail)")
    status: str
    reason: str | None
    created_at: datetime
    ended_at: datetime | None
    legs: list[LegRead]


class NodeRead(BaseModel):
    """A beacon of the map."""

    name: str
    kind: str
    building: str | None
    x: float
    y: float


class TunnelRead(BaseModel):
    """A tunnel of the map."""

    id: int
    a: str
    b: str
    side_a: str
    side_b: str
    length_m: float
    width_m: float | None
    open: bool


class MapRead(BaseModel):
    """The tunnel map in use."""

    id: int
    name: str
    revision: int
    tunnel_width_m: float
    buildings: dict[str, str]
    nodes: list[NodeRead]
    tunnels: list[TunnelRead]


class Login(_Body):
    """Signing in."""

    name: Name = Field(min_length=1, max_length=100)
    password: FreeText = Field(min_length=1, max_length=1000)


class Principal(BaseModel):
    """Who is calling: a user or an API key."""

    kind: Literal["user", "api_key"]
    id: int
    name: str
    is_admin: bool


def robot_row_message(row: Mapping[str, Any]) -> dict[str, Any]:
    """The stream message of a robot stored by plain statements (a row of the robots table)."""
    return robot_read(SimpleNamespace(**row)).model_dump(mode="json")


def robot_read(robot: Robot) -> RobotRead:
    """The public view of a robot row."""
    pose = None
    if robot.pose_x is not None and robot.pose_y is not None:
        pose = PoseRead(x=robot.pose_x, y=robot.pose_y, yaw=robot.pose_yaw or 0.0)
    state = "offline" if not robot.online else ("busy" if robot.trip_id else "idle")
    return RobotRead(
        id=robot.id,
        name=robot.name,
        online=robot.online,
        last_seen_at=robot.last_seen_at,
        layer=robot.layer,
        battery=robot.battery,
        docked=robot.docked,
        last_beacon=robot.last_beacon,
        pose=pose,
        home=robot.home,
        trip_id=_trip_ref(robot.trip_id),
        state=state,
    )


def delivery_read(delivery: Delivery) -> DeliveryRead:
    """The public view of a delivery row and its steps."""
    steps = [StepRead(status=s.status, at=s.at, reason=s.reason) for s in delivery.steps]
    return DeliveryRead(
        id=delivery.id,
        sender=delivery.sender,
        recipient=delivery.recipient,
        pickup=delivery.pickup,
        destination=delivery.destination,
        priority=delivery.priority,
        note=delivery.note,
        status=delivery.status,
        reason=delivery.reason,
        created_at=delivery.created_at,
        updated_at=delivery.updated_at,
        robot_id=delivery.robot_id,
        trip_id=_trip_ref(delivery.trip_id),
        timestamps={s.status: s.at for s in steps},
        steps=steps,
    )


def trip_read(trip: Trip) -> TripRead:
    """The public view of a trip and its legs."""
    return TripRead(
        id=str(trip.id),
        robot_id=trip.robot_id,
        delivery_id=trip.delivery_id,
        status=trip.status,
        reason=trip.reason,
        created_at=trip.created_at,
        ended_at=trip.ended_at,
        legs=[_leg_read(leg) for leg in trip.legs],
    )


def _leg_read(leg: Leg) -> LegRead:
    return LegRead(
        kind=leg.kind,
        to=leg.to_node,
        status=leg.status,
        route=leg.route,
        started_at=leg.started_at,
        arrived_at=leg.arrived_at,
        done_at=leg.done_at,
    )


def _trip_ref(trip_id: int | None) -> str | None:
    return None if trip_id is None else str(trip_id)
