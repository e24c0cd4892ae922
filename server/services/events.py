"""The event log and the outbox: what gets logged, and what the stream publishes after commit."""

from __future__ import annotations

from datetime import datetime
from typing import Any

from sqlalchemy import event
from sqlalchemy.orm import Session

from server.store import events as store

OUTBOX = "hermes_outbox"
LOG = "hermes_log"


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
    """Appends one entry to the event log (written with the session's next `write_log`, at the
    latest when it commits: all of a batch's entries in one statement)."""
    entry = {"at": at, "source": source, "kind": kind, "robot_id": robot_id}
    entry |= {"delivery_id": delivery_id, "trip_id": trip_id, "data": data or {}}
    session.info.setdefault(LOG, []).append(entry)


def log_entries(session: Session, entries: list[dict[str, Any]]) -> None:
    """Appends entries made elsewhere (a trip's transitions), in order, to the session's log."""
    if entries:
        session.info.setdefault(LOG, []).extend(entries)


def write_log(session: Session) -> None:
    """Writes the entries logged so far, in order (before SQL that logs entries of its own)."""
    entries = session.info.pop(LOG, None)
    if entries:
        store.append(session.connection(), entries)


def flush(session: Session) -> None:
    """The session's changes and its log entries, written (before plain SQL reads or logs)."""
    session.flush()
    write_log(session)


def forget_log(session: Session) -> None:
    """Drops the entries of a transaction that rolled back."""
    session.info.pop(LOG, None)


def publish(session: Session, kind: str, payload: dict[str, Any]) -> None:
    """Queues a stream message (`robot`, `delivery`, `trip`) to go out once the session commits."""
    session.info.setdefault(OUTBOX, []).append((kind, payload))


def take_outbox(session: Session) -> list[tuple[str, dict[str, Any]]]:
    """Removes and returns the messages queued on this session."""
    return session.info.pop(OUTBOX, [])


# every session writes what it logged before it commits, and forgets it if it rolls back
event.listen(Session, "before_commit", write_log)
event.listen(Session, "after_rollback", forget_log)
