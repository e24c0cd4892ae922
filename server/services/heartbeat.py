"""The lean path of the heartbeat, in batches: the state reports of many robots stored with one
UPDATE and one INSERT, the idle robots' polls with one UPDATE, whatever the batch's size.

The rows travel as one JSON parameter (`jsonb_to_recordset` on PostgreSQL, `json_each` on
SQLite), so each statement is compiled once and costs one round trip to the database. A report
the lean path cannot judge (a wrong token, an offline robot coming back, a robot whose trip
watches its state) matches no row and goes to the full path, exactly as one at a time did."""

from __future__ import annotations

import json
from datetime import UTC, datetime
from typing import Any

from sqlalchemy import (
    ARRAY,
    Boolean,
    Float,
    Integer,
    String,
    and_,
    any_,
    bindparam,
    case,
    cast,
    column,
    func,
    insert,
    select,
    update,
)
from sqlalchemy.dialects.postgresql import JSONB
from sqlalchemy.engine import Connection

from server.db import UTCDateTime
from server.models import Delivery, Event, Robot
from server.protocol import StateReport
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


def _rows(dialect: str, columns: dict[str, Any]) -> Any:
    """The batch parameter `p_batch` (a JSON array of objects) as a table `v` of `columns`."""
    batch = bindparam("p_batch", type_=String())
    if dialect == "postgresql":
        fields = [column(name, type_) for name, type_ in columns.items()]
        recordset = func.jsonb_to_recordset(cast(batch, JSONB)).table_valued(*fields)
        return recordset.render_derived(name="v", with_types=True)
    each = func.json_each(batch).table_valued("value")
    fields = [func.json_extract(each.c.value, f"$.{name}").label(name) for name in columns]
    return select(*fields).select_from(each).subquery("v")


def _state_update(dialect: str) -> Any:
    v = _rows(dialect, _STATE_COLUMNS).c
    moved = and_(v.beacon.is_not(None), _ROBOTS.c.last_beacon.is_distinct_from(v.beacon))
    return (
        update(_ROBOTS)
        .where(
            _ROBOTS.c.id == v.id,
            _ROBOTS.c.token_hash == v.token_hash,
            _ROBOTS.c.online.is_(True),
            _ROBOTS.c.watch_state.is_(False),
        )
        .values(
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
        .returning(*_ROBOTS.c)
    )


def _poll_update(dialect: str) -> Any:
    v = _rows(dialect, _POLL_COLUMNS).c
    return (
        update(_ROBOTS)
        .where(
            _ROBOTS.c.id == v.id,
            _ROBOTS.c.token_hash == v.token_hash,
            _ROBOTS.c.online.is_(True),
            _ROBOTS.c.trip_id.is_(None),
        )
        .values(last_seen_at=v.now)
        .returning(_ROBOTS.c.id)
    )


_STATEMENTS = {
    (kind, dialect): build(dialect)
    for kind, build in (("state", _state_update), ("poll", _poll_update))
    for dialect in ("postgresql", "sqlite")
}
_INSERT = insert(_EVENTS).values(
    at=bindparam("p_at", type_=UTCDateTime()),
    source="robot",
    kind="state",
    robot_id=bindparam("p_robot", type_=Integer()),
    trip_id=bindparam("p_trip", type_=Integer()),
    data=bindparam("p_data", type_=Event.__table__.c.data.type),
)
_LOCK = (  # PostgreSQL: the batch's rows no other transaction holds, locked here
    select(_ROBOTS.c.id)
    .where(_ROBOTS.c.id == any_(bindparam("p_ids", type_=ARRAY(Integer()))))
    .with_for_update(skip_locked=True)
)
_QUEUED = select(func.count()).select_from(_DELIVERIES).where(_DELIVERIES.c.status == "queued")


def queue_is_empty(connection: Connection) -> bool:
    """Whether no delivery waits for a robot."""
    return connection.execute(_QUEUED).scalar_one() == 0


def _time(dialect: str, now: datetime) -> str:
    """A timestamp as the JSON batch carries it to each database."""
    now = now.astimezone(UTC)
    return now.isoformat() if dialect == "postgresql" else now.strftime(_SQLITE_TIME)


def _run(connection: Connection, kind: str, rows: list[dict[str, Any]]) -> Any:
    dialect = connection.dialect.name
    if dialect == "postgresql":
        rows = _unlocked(connection, rows)
    for row in rows:
        row["now"] = _time(dialect, row["now"])
    return connection.execute(_STATEMENTS[(kind, dialect)], {"p_batch": json.dumps(rows)})


def _unlocked(connection: Connection, rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The rows of robots no other transaction holds, now locked by this one: a robot whose
    row is busy goes to the full path, which waits for it on its own worker thread, instead of
    the whole batch waiting behind one lock. (SQLite has one writer at a time: no such rows.)"""
    free = set(connection.execute(_LOCK, {"p_ids": [row["id"] for row in rows]}).scalars())
    return [row for row in rows if row["id"] in free]


def idle_polls(connection: Connection, polls: list[tuple[int, str, datetime]]) -> set[int]:
    """Idle robots asking for a trip while nothing is queued: notes their signs of life.

    `polls` are (robot id, token, time), one per robot; returns the robots answered here (the
    others need the full path: a wrong token, a robot offline or on a trip)."""
    if not polls:
        return set()
    rows = [{"id": i, "token_hash": hash_token(t), "now": now} for i, t, now in polls]
    return {row.id for row in _run(connection, "poll", rows)}


def store_states(
    connection: Connection, reports: list[tuple[int, str, StateReport, datetime]]
) -> dict[int, dict[str, Any]]:
    """Stores state reports (one per robot) of online robots whose trip is not watching.

    `reports` are (robot id, token, report, time), their beacons already checked. Returns the
    new row of each robot stored here; the others need the full path (a wrong token, an offline
    robot coming back, a robot leaving for a pickup or docking)."""
    if not reports:
        return {}
    rows = [_state_row(*report) for report in reports]
    stored = {row["id"]: dict(row) for row in _run(connection, "state", rows).mappings()}
    entries = [_entry(i, stored[i], r, now) for i, _token, r, now in reports if i in stored]
    if entries:
        connection.execute(_INSERT, entries)
    return stored


def _entry(robot_id: int, row: dict[str, Any], report: StateReport, now: datetime) -> dict:
    """The event log's entry for one stored report."""
    data = report.model_dump(mode="json")
    return {"p_at": now, "p_robot": robot_id, "p_trip": row["trip_id"], "p_data": data}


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
    }
