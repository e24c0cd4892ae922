"""The lean path of the heartbeat, in batches: the state reports of many robots stored with one
UPDATE and one INSERT (one statement on PostgreSQL: `heartbeat_pg.py`), the idle robots' polls
with one UPDATE, whatever the batch's size.

The rows travel as one JSON parameter (`json_each` on SQLite, `jsonb_to_recordset` on
PostgreSQL), so each statement is compiled once and costs one round trip to the database. A
report the lean path cannot judge (a wrong token, an offline robot coming back, a robot whose
trip watches its state) matches no row and goes to the full path, exactly as one at a time did."""

from __future__ import annotations

import json
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import (
    Boolean,
    Float,
    Integer,
    String,
    and_,
    bindparam,
    case,
    exists,
    func,
    insert,
    or_,
    select,
    update,
)
from sqlalchemy.engine import Connection

from server.db import UTCDateTime
from server.models import Delivery, Event, Robot
from server.protocol import StateReport
from server.services import heartbeat_pg
from server.services.staff import hash_token

_ROBOTS, _EVENTS, _DELIVERIES = Robot.__table__, Event.__table__, Delivery.__table__
_STATE_COLUMNS = {
    "id": Integer(),
    "token_hash": String(),
    "now": UTCDateTime(),
    "layer": String(),
    "battery": Float(),
    "docked": Boolean(),
    "x": Float(),
    "y": Float(),
    "yaw": Float(),
    "beacon": String(),
}
_POLL_COLUMNS = {"id": Integer(), "token_hash": String(), "now": UTCDateTime()}
_SQLITE_TIME = "%Y-%m-%d %H:%M:%S.%f"  # how SQLAlchemy stores a DateTime on SQLite


def _rows(columns: dict[str, Any]) -> Any:
    """The batch parameter `p_batch` (a JSON array of objects) as a table `v` (SQLite)."""
    each = func.json_each(bindparam("p_batch", type_=String())).table_valued("value")
    fields = [func.json_extract(each.c.value, f"$.{name}").label(name) for name in columns]
    return select(*fields).select_from(each).subquery("v")


def _state_update(*returned: Any) -> Any:
    v = _rows(_STATE_COLUMNS).c
    moved = and_(v.beacon.is_not(None), _ROBOTS.c.last_beacon.is_distinct_from(v.beacon))
    return (
        update(_ROBOTS)
        .where(
            _ROBOTS.c.id == v.id,
            _ROBOTS.c.token_hash == v.token_hash,
            or_(_ROBOTS.c.online.is_(True), _ROBOTS.c.trip_id.is_(None)),  # or back, idle
            _ROBOTS.c.watch_state.is_(False),
        )
        .values(
            online=True,
            last_seen_at=v.now,
            layer=v.layer,
            battery=v.battery,
            docked=v.docked,
            pose_x=v.x,
            pose_y=v.y,
            pose_yaw=v.yaw,
            previous_beacon=case((moved, _ROBOTS.c.last_beacon), else_=_ROBOTS.c.previous_beacon),
            last_beacon=func.coalesce(v.beacon, _ROBOTS.c.last_beacon),
        )
        .returning(*returned)
    )


def _poll_update() -> Any:
    v = _rows(_POLL_COLUMNS).c
    return (
        update(_ROBOTS)
        .where(
            _ROBOTS.c.id == v.id,
            _ROBOTS.c.token_hash == v.token_hash,
            _ROBOTS.c.online.is_(True),
            # `+ 0` keeps SQLite from walking the trip_id index (every idle robot, each time
            # scanning the whole batch): the robots are found by id instead
            (_ROBOTS.c.trip_id + 0).is_(None),
            ~exists().where(_DELIVERIES.c.status == "queued"),  # else the full path assigns
        )
        .values(last_seen_at=v.now)
        .returning(_ROBOTS.c.id)
    )


_STATE_UPDATE, _POLL_UPDATE = _state_update(*_ROBOTS.c), _poll_update()
_STATE_UPDATE_IDS = _state_update(_ROBOTS.c.id, _ROBOTS.c.trip_id)  # no one follows the stream
_OFFLINE = select(_ROBOTS.c.id).where(
    _ROBOTS.c.id.in_(bindparam("p_ids", expanding=True)), _ROBOTS.c.online.is_(False)
)
_ONLINE = insert(_EVENTS).values(
    at=bindparam("p_at", type_=UTCDateTime()),
    source="server",
    kind="robot_online",
    robot_id=bindparam("p_robot", type_=Integer()),
    data={},
)
_INSERT = insert(_EVENTS).values(
    at=bindparam("p_at", type_=UTCDateTime()),
    source="robot",
    kind="state",
    robot_id=bindparam("p_robot", type_=Integer()),
    trip_id=bindparam("p_trip", type_=Integer()),
    data=bindparam("p_data", type_=Event.__table__.c.data.type),
)


def _run(connection: Connection, statement: Any, rows: list[dict[str, Any]]) -> Any:
    """Runs a SQLite batch statement on the rows, their times as SQLite stores them."""
    rows = [{**row, "now": row["now"].astimezone(UTC).strftime(_SQLITE_TIME)} for row in rows]
    return connection.execute(statement, {"p_batch": json.dumps(rows)})


def idle_polls(connection: Connection, polls: list[tuple[int, str, datetime]]) -> set[int]:
    """Idle robots asking for a trip while nothing is queued: notes their signs of life.

    `polls` are (robot id, token, time), one per robot; returns the robots answered here (the
    others need the full path: a wrong token, a robot offline or on a trip)."""
    if not polls:
        return set()
    rows = [{"id": i, "token_hash": hash_token(t), "now": now} for i, t, now in polls]
    if connection.dialect.name == "postgresql":
        return heartbeat_pg.idle_polls(connection, rows)
    return {row.id for row in _run(connection, _POLL_UPDATE, rows)}


def store_states(
    connection: Connection,
    reports: list[tuple[int, str, StateReport, datetime]],
    *,
    whole_rows: bool = True,
) -> dict[int, dict[str, Any]]:
    """Stores state reports (one per robot) of robots whose trip is not watching; an idle robot
    that was offline is back (online, and logged so, as the full path's `touch` does).

    `reports` are (robot id, token, report, time), their beacons already checked. Returns the
    new row of each robot stored here (with `whole_rows` False, only its id and trip: for when
    no one follows the stream); the others need the full path (a wrong token, a robot leaving
    for a pickup or docking)."""
    if not reports:
        return {}
    rows = [_state_row(*report) for report in reports]
    if connection.dialect.name == "postgresql":
        return heartbeat_pg.store_states(connection, rows, whole_rows=whole_rows)
    offline = set(connection.execute(_OFFLINE, {"p_ids": [r["id"] for r in rows]}).scalars())
    update = _STATE_UPDATE if whole_rows else _STATE_UPDATE_IDS
    stored = {row["id"]: dict(row) for row in _run(connection, update, rows).mappings()}
    back = [
        {"p_at": r["now"], "p_robot": r["id"]} for r in rows if r["id"] in offline & set(stored)
    ]
    if back:  # logged as the full path's `touch` does, before the report
        connection.execute(_ONLINE, back)
    entries = [_entry(row, stored[row["id"]]) for row in rows if row["id"] in stored]
    if entries:
        connection.execute(_INSERT, entries)
    return stored


def _entry(row: dict[str, Any], stored: dict[str, Any]) -> dict[str, Any]:
    """The event log's entry for one stored report."""
    return {
        "p_at": row["now"],
        "p_robot": row["id"],
        "p_trip": stored["trip_id"],
        "p_data": row["data"],
    }


def _state_row(robot_id: int, token: str, report: StateReport, now: datetime) -> dict[str, Any]:
    pose = report.pose
    return {
        "id": robot_id,
        "token_hash": hash_token(token),
        "now": now,
        "layer": report.layer,
        "battery": report.battery,
        "docked": report.docked,
        "x": pose.x if pose else None,
        "y": pose.y if pose else None,
        "yaw": pose.yaw if pose else None,
        "beacon": report.last_beacon,
        "data": report.model_dump(mode="json"),
    }
