"""The event log: entries appended, a batch's entries in one statement."""

from __future__ import annotations

from typing import Any

from sqlalchemy import insert
from sqlalchemy.engine import Connection

from server.models import Event

EVENTS = Event.__table__


# With RETURNING, SQLAlchemy sends many rows as one multi-row INSERT on both databases
# ("insertmanyvalues"), not one statement per entry.
_APPEND = insert(EVENTS).returning(EVENTS.c.id, sort_by_parameter_order=True)


def append(connection: Connection, entries: list[dict[str, Any]]) -> None:
    """Writes log entries, in order (each: at, source, kind, robot_id, delivery_id, trip_id,
    data), in one statement."""
    if entries:
        connection.execute(_APPEND, entries).close()
