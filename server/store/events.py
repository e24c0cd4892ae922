"""The event log: entries appended, a batch's entries in one statement."""

from __future__ import annotations

from typing import Any

from sqlalchemy import insert
from sqlalchemy.engine import Connection

from server.models import Event

EVENTS = Event.__table__


def append(connection: Connection, entries: list[dict[str, Any]]) -> None:
    """Writes log entries, in order (each: at, source, kind, robot_id, delivery_id, trip_id,
    data), in one statement (executemany: psycopg sends them in one pipeline; a multi-row
    INSERT ... RETURNING measured slower)."""
    if entries:
        connection.execute(insert(EVENTS), entries)
