"""Staff accounts, API keys and browser sessions."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import delete, select
from sqlalchemy.orm import Session

from server.models import ApiKey, StaffSession, User


def add(session: Session, row: User | ApiKey | StaffSession) -> None:
    """Adds a user, an API key or a session (flushed: a duplicate name raises here)."""
    session.add(row)
    session.flush()


def user_named(session: Session, name: str) -> User | None:
    """The user with this name, if any."""
    return session.scalars(select(User).where(User.name == name)).first()


def api_key(session: Session, key_hash: str) -> ApiKey | None:
    """The API key with this hash, if one was issued."""
    return session.scalars(select(ApiKey).where(ApiKey.key_hash == key_hash)).first()


def session_user(session: Session, token_hash: str) -> tuple[User, datetime] | None:
    """The user of the browser session with this hash, and when the session expires."""
    row = session.execute(
        select(User, StaffSession.expires_at)
        .join(StaffSession, StaffSession.user_id == User.id)
        .where(StaffSession.token_hash == token_hash)
    ).first()
    return None if row is None else (row[0], row[1])


def end_session(session: Session, token_hash: str) -> bool:
    """Deletes the browser session with this hash; whether there was one."""
    done = session.execute(delete(StaffSession).where(StaffSession.token_hash == token_hash))
    return bool(done.rowcount)


def purge_expired(session: Session, now: datetime) -> int:
    """Deletes the sessions that have expired; how many."""
    done = session.execute(delete(StaffSession).where(StaffSession.expires_at <= now))
    return done.rowcount or 0
