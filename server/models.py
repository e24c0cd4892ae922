"""The server's tables: the map, robots, deliveries, trips and legs, staff, and the event log."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import JSON, Boolean, Float, ForeignKey, Integer, String, Text, UniqueConstraint
from sqlalchemy.orm import Mapped, mapped_column, relationship

from server.db import Base, UTCDateTime


class TunnelMapRow(Base):
    """One imported version of the tunnel map; the highest id is the one in use."""

    __tablename__ = "tunnel_maps"

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(200))
    revision: Mapped[int] = mapped_column(Integer, default=1)  # bumped on every change
    tunnel_width_m: Mapped[float] = mapped_column(Float)
    source: Mapped[dict[str, Any]] = mapped_column(JSON)  # the map file as imported
    imported_at: Mapped[datetime] = mapped_column(UTCDateTime)
    nodes: Mapped[list[NodeRow]] = relationship(
        back_populates="map", order_by="NodeRow.id", cascade="all, delete-orphan"
    )
    tunnels: Mapped[list[TunnelRow]] = relationship(
        back_populates="map", order_by="TunnelRow.id", cascade="all, delete-orphan"
    )


class NodeRow(Base):
    """A beacon of the map: an intersection or a building's dock."""

    __tablename__ = "nodes"
    __table_args__ = (UniqueConstraint("map_id", "name"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    map_id: Mapped[int] = mapped_column(ForeignKey("tunnel_maps.id"), index=True)
    name: Mapped[str] = mapped_column(String(100))
    kind: Mapped[str] = mapped_column(String(20))
    building: Mapped[str | None] = mapped_column(String(200))
    x: Mapped[float] = mapped_column(Float)
    y: Mapped[float] = mapped_column(Float)
    map: Mapped[TunnelMapRow] = relationship(back_populates="nodes")


class TunnelRow(Base):
    """A tunnel between two nodes, leaving each on a compass side; it can be closed."""

    __tablename__ = "tunnels"

    id: Mapped[int] = mapped_column(primary_key=True)
    map_id: Mapped[int] = mapped_column(ForeignKey("tunnel_maps.id"), index=True)
    a: Mapped[str] = mapped_column(String(100))
    side_a: Mapped[str] = mapped_column(String(5))
    b: Mapped[str] = mapped_column(String(100))
    side_b: Mapped[str] = mapped_column(String(5))
    length_m: Mapped[float] = mapped_column(Float)
    width_m: Mapped[float | None] = mapped_column(Float)
    open: Mapped[bool] = mapped_column(Boolean, default=True)
    map: Mapped[TunnelMapRow] = relationship(back_populates="tunnels")


class Building(Base):
    """A building the mail service reaches, and the node of its dock."""

    __tablename__ = "buildings"
    __table_args__ = (UniqueConstraint("map_id", "name"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    map_id: Mapped[int] = mapped_column(ForeignKey("tunnel_maps.id"), index=True)
    name: Mapped[str] = mapped_column(String(200))
    node: Mapped[str] = mapped_column(String(100))


class Robot(Base):
    """A robot: its hashed token and its latest reported state as columns."""

    __tablename__ = "robots"

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(100), unique=True)
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime)
    home: Mapped[str | None] = mapped_column(String(100))  # the dock it returns to
    online: Mapped[bool] = mapped_column(Boolean, default=False)
    last_seen_at: Mapped[datetime | None] = mapped_column(UTCDateTime)
    layer: Mapped[str | None] = mapped_column(String(50))
    battery: Mapped[float | None] = mapped_column(Float)
    docked: Mapped[bool] = mapped_column(Boolean, default=False)
    last_beacon: Mapped[str | None] = mapped_column(String(100))
    previous_beacon: Mapped[str | None] = mapped_column(String(100))
    pose_x: Mapped[float | None] = mapped_column(Float)
    pose_y: Mapped[float | None] = mapped_column(Float)
    pose_yaw: Mapped[float | None] = mapped_column(Float)
    trip_id: Mapped[int | None] = mapped_column(Integer, index=True)  # the trip under way


class Delivery(Base):
    """A mail request between two buildings and where it stands."""

    __tablename__ = "deliveries"

    id: Mapped[int] = mapped_column(primary_key=True)
    sender: Mapped[str] = mapped_column(String(200))
    recipient: Mapped[str] = mapped_column(String(200))
    pickup: Mapped[str] = mapped_column(String(200))
    destination: Mapped[str] = mapped_column(String(200))
    priority: Mapped[str] = mapped_column(String(10))
    urgent: Mapped[bool] = mapped_column(Boolean, default=False)  # for ordering the queue
    note: Mapped[str | None] = mapped_column(Text)
    status: Mapped[str] = mapped_column(String(20), index=True)
    reason: Mapped[str | None] = mapped_column(Text)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime, index=True)
    updated_at: Mapped[datetime] = mapped_column(UTCDateTime)
    robot_id: Mapped[int | None] = mapped_column(ForeignKey("robots.id"))
    trip_id: Mapped[int | None] = mapped_column(Integer)  # the trip carrying it now
    steps: Mapped[list[DeliveryStep]] = relationship(
        order_by="DeliveryStep.id", cascade="all, delete-orphan"
    )


class DeliveryStep(Base):
    """One status change of a delivery, with its time and reason."""

    __tablename__ = "delivery_steps"

    id: Mapped[int] = mapped_column(primary_key=True)
    delivery_id: Mapped[int] = mapped_column(ForeignKey("deliveries.id"), index=True)
    status: Mapped[str] = mapped_column(String(20))
    at: Mapped[datetime] = mapped_column(UTCDateTime)
    reason: Mapped[str | None] = mapped_column(Text)


class Trip(Base):
    """One robot carrying one delivery: a sequence of legs."""

    __tablename__ = "trips"

    id: Mapped[int] = mapped_column(primary_key=True)
    robot_id: Mapped[int] = mapped_column(ForeignKey("robots.id"), index=True)
    # None: a repositioning trip, which only moves its robot out of another's way
    delivery_id: Mapped[int | None] = mapped_column(ForeignKey("deliveries.id"), index=True)
    status: Mapped[str] = mapped_column(String(20))  # active | done | aborted
    reason: Mapped[str | None] = mapped_column(Text)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime)
    ended_at: Mapped[datetime | None] = mapped_column(UTCDateTime)
    legs: Mapped[list[Leg]] = relationship(
        back_populates="trip", order_by="Leg.seq", cascade="all, delete-orphan"
    )


class Leg(Base):
    """A stretch of a trip to one dock: pickup, delivery or return."""

    __tablename__ = "legs"
    __table_args__ = (UniqueConstraint("trip_id", "seq"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    trip_id: Mapped[int] = mapped_column(ForeignKey("trips.id"), index=True)
    seq: Mapped[int] = mapped_column(Integer)
    kind: Mapped[str] = mapped_column(String(10))  # pickup | delivery | return
    to_node: Mapped[str] = mapped_column(String(100))
    status: Mapped[str] = mapped_column(String(10))  # pending|active|docking|arrived|done
    route: Mapped[list[str] | None] = mapped_column(JSON)
    started_at: Mapped[datetime | None] = mapped_column(UTCDateTime)
    arrived_at: Mapped[datetime | None] = mapped_column(UTCDateTime)
    done_at: Mapped[datetime | None] = mapped_column(UTCDateTime)
    trip: Mapped[Trip] = relationship(back_populates="legs")


class User(Base):
    """A member of the mail staff, with an Argon2 password hash."""

    __tablename__ = "users"

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(100), unique=True)
    password_hash: Mapped[str] = mapped_column(String(200))
    is_admin: Mapped[bool] = mapped_column(Boolean, default=False)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime)


class DeliveryRequestKey(Base):
    """An `Idempotency-Key` a caller submitted a delivery with: a retry gets that delivery."""

    __tablename__ = "delivery_request_keys"
    __table_args__ = (UniqueConstraint("caller", "key"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    caller: Mapped[str] = mapped_column(String(40))  # "user:3", "api_key:7"
    key: Mapped[str] = mapped_column(String(200))
    request_hash: Mapped[str] = mapped_column(String(64))  # SHA-256 of the request as sent
    delivery_id: Mapped[int] = mapped_column(ForeignKey("deliveries.id"))
    created_at: Mapped[datetime] = mapped_column(UTCDateTime)


class StaffSession(Base):
    """A signed-in browser session; the cookie holds the secret, the row its hash."""

    __tablename__ = "staff_sessions"

    id: Mapped[int] = mapped_column(primary_key=True)
    user_id: Mapped[int] = mapped_column(ForeignKey("users.id"), index=True)
    token_hash: Mapped[str] = mapped_column(String(64), unique=True)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime)
    expires_at: Mapped[datetime] = mapped_column(UTCDateTime)


class ApiKey(Base):
    """A key for tools, stored as a hash."""

    __tablename__ = "api_keys"

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(100), unique=True)
    key_hash: Mapped[str] = mapped_column(String(64), unique=True)
    is_admin: Mapped[bool] = mapped_column(Boolean, default=False)
    created_at: Mapped[datetime] = mapped_column(UTCDateTime)


class Event(Base):
    """The append-only log: everything robots report and everything the server decides."""

    __tablename__ = "events"

    id: Mapped[int] = mapped_column(primary_key=True)
    at: Mapped[datetime] = mapped_column(UTCDateTime, index=True)
    source: Mapped[str] = mapped_column(String(10))  # robot | server | staff
    kind: Mapped[str] = mapped_column(String(40))
    robot_id: Mapped[int | None] = mapped_column(Integer, index=True)
    delivery_id: Mapped[int | None] = mapped_column(Integer, index=True)
    trip_id: Mapped[int | None] = mapped_column(Integer)
    data: Mapped[dict[str, Any]] = mapped_column(JSON, default=dict)
