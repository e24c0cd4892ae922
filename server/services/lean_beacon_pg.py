"""PostgreSQL's writes of a lean beacon in one statement: the robot's move, its leg's route or
status, and the log entries, in one round trip (SQLite, with no data-modifying WITH, runs the
three statements of `lean_beacon.py`). Fewer round trips matter here: after each one the
writer thread waits for the interpreter's lock again, behind the event loop.

The writer's connection is in autocommit (no BEGIN and COMMIT round trips), so the row read
before is no longer locked (or was not read at all: `lean_beacon`'s `known`): the statement
locks the robot, then its leg (the order every robot call takes; a row another transaction
holds is skipped, not waited for), and writes only if both are still as read. Otherwise it
writes nothing, and the row is read again or the full path answers, under its own locks."""

from __future__ import annotations

import json
from collections.abc import Mapping
from datetime import datetime
from typing import Any

from sqlalchemy import text
from sqlalchemy.engine import Connection

from server.models import Robot

_WRITE = text(
    """
    WITH target AS (
        SELECT robots.id FROM robots
        WHERE robots.id = :p_id AND robots.token_hash = CAST(:p_token_hash AS text)
            AND robots.online AND NOT robots.watch_state
            AND robots.trip_id IS NOT DISTINCT FROM CAST(:p_trip AS integer)
            AND robots.last_beacon IS NOT DISTINCT FROM CAST(:p_was_last AS text)
            AND robots.previous_beacon IS NOT DISTINCT FROM CAST(:p_was_previous AS text)
        FOR UPDATE SKIP LOCKED
    ),
    current_leg AS (
        SELECT legs.id FROM legs
        WHERE legs.id = CAST(:p_leg AS integer) AND legs.status = CAST(:p_was_status AS text)
            AND CAST(legs.route AS jsonb) IS NOT DISTINCT FROM CAST(:p_was_route AS jsonb)
            AND EXISTS (SELECT 1 FROM target)
        FOR UPDATE SKIP LOCKED
    ),
    moved AS (
        UPDATE robots SET
            last_beacon = :p_beacon, previous_beacon = :p_previous, docked = false,
            watch_state = :p_watch, last_seen_at = CAST(:p_now AS timestamptz)
        FROM target
        WHERE robots.id = target.id
            AND (CAST(:p_leg AS integer) IS NULL OR EXISTS (SELECT 1 FROM current_leg))
        RETURNING robots.*
    ),
    leg AS (
        UPDATE legs SET route = CAST(:p_route AS json), status = :p_status
        WHERE :p_leg_changes AND legs.id = CAST(:p_leg AS integer)
            AND EXISTS (SELECT 1 FROM moved)
    ),
    logged AS (
        INSERT INTO events (at, source, kind, robot_id, trip_id, data)
        SELECT CAST(:p_now AS timestamptz), e.source, e.kind, :p_id, CAST(:p_trip AS integer),
            e.data
        FROM json_to_recordset(CAST(:p_log AS json)) AS e(source text, kind text, data json)
        WHERE EXISTS (SELECT 1 FROM moved)
    )
    SELECT * FROM moved
    """
).columns(*Robot.__table__.c)


def write_beacon(
    connection: Connection,
    *,
    was: Mapping[str, Any],
    values: dict[str, Any],
    leg: tuple[int, list[str] | None, str] | None,
    entries: list[tuple[str, str, dict]],
    now: datetime,
) -> dict[str, Any] | None:
    """Stores the move (`values`: beacon, previous, watch), the leg's new (id, route, status)
    if given, and the log entries (source, kind, data), if the robot and its leg are still as
    read (`was`: the row `lean_beacon` read); returns the robot's new row, or None if they
    changed meanwhile (nothing is written: the full path answers)."""
    _leg_id, route, status = leg if leg is not None else (None, None, None)
    params = {
        "p_id": was["id"],
        "p_token_hash": was["token_hash"],
        "p_trip": was["trip_id"],
        "p_was_last": was["last_beacon"],
        "p_was_previous": was["previous_beacon"],
        "p_leg": was["leg_id"],
        "p_was_status": was["leg_status"],
        "p_was_route": None if was["route"] is None else json.dumps(was["route"]),
        "p_beacon": values["beacon"],
        "p_previous": values["previous"],
        "p_watch": values["watch"],
        "p_now": now.isoformat(),
        "p_leg_changes": leg is not None,
        "p_route": None if route is None else json.dumps(route),
        "p_status": status,
        "p_log": json.dumps([{"source": s, "kind": k, "data": d} for s, k, d in entries]),
    }
    row = connection.execute(_WRITE, params).mappings().first()
    return None if row is None else dict(row)
