"""PostgreSQL's heartbeat batch in one statement each: the robots' rows are locked (skipping
those another transaction holds), updated, and for state reports logged, in one round trip.

A robot whose row is busy goes to the full path, which waits for it on its own worker thread,
instead of the whole batch waiting behind one lock. The statements do what the SQLite ones in
`heartbeat.py` do in two (SQLite has no data-modifying WITH and one writer at a time)."""

from __future__ import annotations

import json
from typing import Any

from sqlalchemy import text
from sqlalchemy.engine import Connection

from server.models import Robot

_STATE_FIELDS = (
    "id int, token_hash text, now timestamptz, layer text, battery float8, docked boolean, "
    "x float8, y float8, yaw float8, beacon text, data jsonb"
)
_STATES_SQL = f"""
    WITH v AS (SELECT * FROM jsonb_to_recordset(CAST(:p_batch AS jsonb)) AS v({_STATE_FIELDS})),
    free AS (
        SELECT robots.id, robots.online AS was_online FROM robots JOIN v ON v.id = robots.id
        FOR UPDATE OF robots SKIP LOCKED
    ),
    stored AS (
        UPDATE robots SET
            online = true, last_seen_at = v.now,
            layer = v.layer, battery = v.battery, docked = v.docked,
            pose_x = v.x, pose_y = v.y, pose_yaw = v.yaw,
            previous_beacon = CASE
                WHEN v.beacon IS NOT NULL AND robots.last_beacon IS DISTINCT FROM v.beacon
                THEN robots.last_beacon ELSE robots.previous_beacon END,
            last_beacon = COALESCE(v.beacon, robots.last_beacon)
        FROM v JOIN free ON free.id = v.id
        WHERE robots.id = v.id AND robots.token_hash = v.token_hash
            AND (robots.online OR robots.trip_id IS NULL) AND NOT robots.watch_state
        RETURNING robots.*
    ),
    logged AS (
        INSERT INTO events (at, source, kind, robot_id, trip_id, data)
        SELECT e.at, e.source, e.kind, e.robot_id, e.trip_id, e.data FROM (
            SELECT 0 AS ord, v.now AS at, 'server' AS source, 'robot_online' AS kind,
                stored.id AS robot_id, CAST(NULL AS integer) AS trip_id,
                CAST('{{}}' AS json) AS data
            FROM stored JOIN v ON v.id = stored.id JOIN free ON free.id = stored.id
            WHERE NOT free.was_online
            UNION ALL
            SELECT 1, v.now, 'robot', 'state', stored.id, stored.trip_id, CAST(v.data AS json)
            FROM stored JOIN v ON v.id = stored.id
        ) AS e ORDER BY e.ord, e.robot_id
    )
    SELECT {{columns}} FROM stored
    """
_STATES = text(_STATES_SQL.replace("{columns}", "*")).columns(*Robot.__table__.c)
# when no one follows the stream, only which robots were stored (converting whole rows cost
# the writer thread more of the interpreter's time than anything else it did)
_STATES_IDS = text(_STATES_SQL.replace("{columns}", "id")).columns(Robot.__table__.c.id)
_POLLS = text(
    """
    WITH v AS (
        SELECT * FROM jsonb_to_recordset(CAST(:p_batch AS jsonb))
            AS v(id int, token_hash text, now timestamptz)
    ),
    free AS (
        SELECT robots.id FROM robots JOIN v ON v.id = robots.id
        FOR UPDATE OF robots SKIP LOCKED
    )
    UPDATE robots SET last_seen_at = v.now
    FROM v JOIN free ON free.id = v.id
    WHERE robots.id = v.id AND robots.token_hash = v.token_hash
        AND robots.online AND robots.trip_id IS NULL
        AND NOT EXISTS (SELECT 1 FROM deliveries WHERE deliveries.status = 'queued')
    RETURNING robots.id
    """
)


def store_states(
    connection: Connection, rows: list[dict[str, Any]], *, whole_rows: bool = True
) -> dict[int, dict]:
    """Stores and logs the state rows (one per robot); the new row of each robot stored (or
    only its id, unless `whole_rows`)."""
    batch = json.dumps([{**row, "now": row["now"].isoformat()} for row in rows])
    if not whole_rows:
        ids = connection.execute(_STATES_IDS, {"p_batch": batch}).scalars()
        return {robot_id: {"id": robot_id} for robot_id in ids}
    result = connection.execute(_STATES, {"p_batch": batch}).mappings()
    return {row["id"]: dict(row) for row in result}


def idle_polls(connection: Connection, rows: list[dict[str, Any]]) -> set[int]:
    """Notes the signs of life of idle online robots; the robots answered."""
    batch = json.dumps([{**row, "now": row["now"].isoformat()} for row in rows])
    return set(connection.execute(_POLLS, {"p_batch": batch}).scalars())
