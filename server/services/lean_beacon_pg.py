"""PostgreSQL's writes of a lean beacon in one statement: the robot's move, its leg's route or
status, and the log entries, in one round trip (SQLite, with no data-modifying WITH, runs the
three statements of `lean_beacon.py`). Fewer round trips matter here: after each one the
writer thread waits for the interpreter's lock again, behind the event loop."""

from __future__ import annotations

import json
from datetime import datetime
from typing import Any

from sqlalchemy import text
from sqlalchemy.engine import Connection

from server.models import Robot

_WRITE = text(
    """
    WITH moved AS (
        UPDATE robots SET
            last_beacon = :p_beacon, previous_beacon = :p_previous, docked = false,
            watch_state = :p_watch, last_seen_at = CAST(:p_now AS timestamptz)
        WHERE robots.id = :p_id
        RETURNING robots.*
    ),
    leg AS (
        UPDATE legs SET route = CAST(:p_route AS json), status = :p_status
        WHERE legs.id = CAST(:p_leg AS integer)
    ),
    logged AS (
        INSERT INTO events (at, source, kind, robot_id, trip_id, data)
        SELECT CAST(:p_now AS timestamptz), e.source, e.kind, :p_id, CAST(:p_trip AS integer),
            e.data
        FROM json_to_recordset(CAST(:p_log AS json)) AS e(source text, kind text, data json)
    )
    SELECT * FROM moved
    """
).columns(*Robot.__table__.c)


def write_beacon(
    connection: Connection,
    *,
    robot_id: int,
    values: dict[str, Any],
    leg: tuple[int, list[str] | None, str] | None,
    trip_id: int | None,
    entries: list[tuple[str, str, dict]],
    now: datetime,
) -> dict[str, Any]:
    """Stores the move (`values`: beacon, previous, watch), the leg's (id, route, status) if
    given, and the log entries (source, kind, data); returns the robot's new row."""
    leg_id, route, status = leg if leg is not None else (None, None, None)
    params = {
        "p_id": robot_id,
        "p_beacon": values["beacon"],
        "p_previous": values["previous"],
        "p_watch": values["watch"],
        "p_now": now.isoformat(),
        "p_leg": leg_id,
        "p_route": None if route is None else json.dumps(route),
        "p_status": status,
        "p_trip": trip_id,
        "p_log": json.dumps([{"source": s, "kind": k, "data": d} for s, k, d in entries]),
    }
    return dict(connection.execute(_WRITE, params).mappings().one())
