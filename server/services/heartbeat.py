"""The lean path of the heartbeat: one UPDATE and one INSERT for a state report that changes
nothing but the robot's latest state (the common case, every second, from every robot).

The statements are built once with bound parameters: building them per call costs more than
running them."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import (
    JSON,
    Boolean,
    Float,
    Integer,
    String,
    and_,
    bindparam,
    case,
    cast,
    func,
    insert,
    select,
    update,
)
from sqlalchemy.engine import Connection

from server.db import UTCDateTime
from server.models import Delivery, Event, Robot
from server.protocol import StateReport
from server.services.maps import MapView
from server.services.staff import hash_token

_ROBOTS = Robot.__table__
_EVENTS = Event.__table__
_DELIVERIES = Delivery.__table__


def _param(name: str, type_: Any) -> Any:
    return bindparam(name, type_=type_)


def _build_update() -> Any:
    beacon = cast(_param("p_beacon", String()), String())
    moved = and_(beacon.is_not(None), _ROBOTS.c.last_beacon.is_distinct_from(beacon))
    return (
        update(_ROBOTS)
        .where(
            _ROBOTS.c.id == _param("p_id", Integer()),
            _ROBOTS.c.token_hash == _param("p_token_hash", String()),
            _ROBOTS.c.online.is_(True),
            _ROBOTS.c.watch_state.is_(False),
        )
        .values(
            last_seen_at=_param("p_now", UTCDateTime()),
            layer=_param("p_layer", String()),
            battery=_param("p_battery", Float()),
            docked=_param("p_docked", Boolean()),
            pose_x=_param("p_x", Float()),
            pose_y=_param("p_y", Float()),
            pose_yaw=_param("p_yaw", Float()),
            previous_beacon=case((moved, _ROBOTS.c.last_beacon), else_=_ROBOTS.c.previous_beacon),
            last_beacon=func.coalesce(beacon, _ROBOTS.c.last_beacon),
        )
        .returning(*_ROBOTS.c)
    )


_UPDATE = _build_update()
_INSERT = insert(_EVENTS).values(
    at=_param("p_at", UTCDateTime()),
    source="robot",
    kind="state",
    robot_id=_param("p_robot", Integer()),
    trip_id=_param("p_trip", Integer()),
    data=_param("p_data", JSON()),
)


_POLL = (
    update(_ROBOTS)
    .where(
        _ROBOTS.c.id == _param("p_id", Integer()),
        _ROBOTS.c.token_hash == _param("p_token_hash", String()),
        _ROBOTS.c.online.is_(True),
        _ROBOTS.c.trip_id.is_(None),
    )
    .values(last_seen_at=_param("p_now", UTCDateTime()))
    .returning(_ROBOTS.c.id)
)
_QUEUED = select(func.count()).select_from(_DELIVERIES).where(_DELIVERIES.c.status == "queued")


def queue_is_empty(connection: Connection) -> bool:
    """Whether no delivery waits for a robot."""
    return connection.execute(_QUEUED).scalar_one() == 0


def lean_idle_poll(*, connection: Connection, robot_id: int, token: str, now: datetime) -> bool:
    """An idle robot asking for a trip while nothing is queued: notes the sign of life.

    False when the full path must answer (a wrong token, a robot offline or on a trip)."""
    params = {"p_id": robot_id, "p_token_hash": hash_token(token), "p_now": now}
    return connection.execute(_POLL, params).first() is not None


def lean_heartbeat(
    *,
    connection: Connection,
    robot_id: int,
    token: str,
    report: StateReport,
    view: MapView,
    now: datetime,
) -> dict[str, Any] | None:
    """Stores the report if the robot is online and its trip is not watching its state.

    Returns the robot's new row, or None when the full path must handle the report (a wrong
    token, an offline robot coming back, a robot leaving for a pickup or docking)."""
    if report.last_beacon is not None:
        view.check_node(report.last_beacon, "last_beacon")
    pose = report.pose
    params = {
        "p_id": robot_id,
        "p_token_hash": hash_token(token),
        "p_now": now,
        "p_layer": report.layer,
        "p_battery": report.battery,
        "p_docked": report.docked,
        "p_x": pose.x if pose else None,
        "p_y": pose.y if pose else None,
        "p_yaw": pose.yaw if pose else None,
        "p_beacon": report.last_beacon,
    }
    row = connection.execute(_UPDATE, params).mappings().first()
    if row is None:
        return None
    connection.execute(
        _INSERT,
        {
            "p_at": now,
            "p_robot": robot_id,
            "p_trip": row["trip_id"],
            "p_data": report.model_dump(mode="json"),
        },
    )
    return dict(row)
