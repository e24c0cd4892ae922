"""The event log: entries appended, a batch's entries in one statement."""

from __future__ import annotations

from typing import Any

from sqlalchemy import insert, select
from sqlalchemy.engine import Connection
from sqlalchemy.orm import Session

from server.models import Event

EVENTS = Event.__table__


def append(connection: Connection, entries: list[dict[str, Any]]) -> None:
    """Writes log entries, in order (each: at, source, kind, robot_id, delivery_id, trip_id,
    data), in one statement (executemany: psycopg sends them in one pipeline; a multi-row
    INSERT ... RETURNING measured slower)."""
    if entries:
        connection.execute(insert(EVENTS), entries)


def latest(session: Session, robot_id: int, limit: int) -> list[Event]:
    """The robot's latest entries, newest first."""
    query = select(Event).where(Event.robot_id == robot_id).order_by(Event.id.desc()).limit(limit)
    return list(session.scalars(query))


def latest_data(session: Session, robot_id: int, kind: str) -> dict[str, Any] | None:
    """The data of the robot's latest entry of this kind, if any."""
    query = (
        select(Event.data)
        .where(Event.robot_id == robot_id, Event.kind == kind)
        .order_by(Event.id.desc())
        .limit(1)
    )
    return session.scalar(query)
