"""The event log and the outbox: what gets logged, and what the stream publishes after commit."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy.orm import Session

from server.models import Event

OUTBOX = "hermes_outbox"


def log(
    session: Session,
    *,
    at: datetime,
    source: str,
    kind: str,
    robot_id: int | None = None,
    delivery_id: int | None = None,
    trip_id: int | None = None,
    data: dict[str, Any] | None = None,
) -> None:
    """Appends one entry to the event log."""
    session.add(
        Event(
            at=at,
            source=source,
            kind=kind,
            robot_id=robot_id,
            delivery_id=delivery_id,
            trip_id=trip_id,
            data=data or {},
        )
    )


def publish(session: Session, kind: str, payload: dict[str, Any]) -> None:
    """Queues a stream message (`robot`, `delivery`, `trip`) to go out once the session commits."""
    session.info.setdefault(OUTBOX, []).append((kind, payload))


def take_outbox(session: Session) -> list[tuple[str, dict[str, Any]]]:
    """Removes and returns the messages queued on this session."""
    return session.info.pop(OUTBOX, [])
