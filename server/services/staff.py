"""Staff accounts, API keys, browser sessions, and the hashing of every secret."""

from __future__ import annotations

import contextlib
import hashlib
import os
import secrets
import threading
from concurrent.futures import ThreadPoolExecutor
from datetime import datetime, timedelta

from argon2 import PasswordHasher
from argon2.exceptions import InvalidHashError, VerificationError
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from server.models import ApiKey, StaffSession, User
from server.schemas import Principal
from server.services import events
from server.services.errors import Conflict, Forbidden, Unauthenticated
from server.store import staff as store

_HASHER = PasswordHasher()
# checked when no user has the name given, so that an unknown name costs what a wrong password does
_UNKNOWN_USER_HASH = _HASHER.hash(secrets.token_urlsafe(16))
LOWEST_PRIORITY = 19  # the nice value of the thread that checks passwords


def _lower_priority() -> None:
    """Makes the calling thread the scheduler's last choice (Linux schedules threads one by
    one; elsewhere the thread keeps the process's priority)."""
    with contextlib.suppress(AttributeError, OSError):
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), LOWEST_PRIORITY)


# every password check runs here: one at a time, at the lowest priority, so that a flood of
# sign-in attempts takes only the processor time the robots' calls leave (argon2 releases the GIL)
_CHECKER = ThreadPoolExecutor(1, thread_name_prefix="password-check", initializer=_lower_priority)


def new_secret(prefix: str) -> str:
    """A fresh random secret (256 bits), tagged with what it is for."""
    return f"{prefix}_{secrets.token_urlsafe(32)}"


def hash_token(token: str) -> str:
    """The SHA-256 of a high-entropy token: what the database keeps instead of it."""
    return hashlib.sha256(token.encode()).hexdigest()


def create_user(
    *, session: Session, name: str, password: str | None, admin: bool, now: datetime
) -> tuple[User, str]:
    """Creates a staff account; generates a password when none is given; returns both."""
    password = password or secrets.token_urlsafe(12)
    user = User(name=name, password_hash=_HASHER.hash(password), is_admin=admin, created_at=now)
    _add_unique(session, user, f"a user called {name!r} already exists")
    events.log(session, at=now, source="staff", kind="user_created", data={"name": name})
    session.commit()
    return user, password


def create_api_key(
    *, session: Session, name: str, admin: bool, now: datetime
) -> tuple[ApiKey, str]:
    """Creates an API key for tools; returns the row and the key (shown once)."""
    key = new_secret("hk")
    row = ApiKey(name=name, key_hash=hash_token(key), is_admin=admin, created_at=now)
    _add_unique(session, row, f"an API key called {name!r} already exists")
    events.log(session, at=now, source="staff", kind="api_key_created", data={"name": name})
    session.commit()
    return row, key


def sign_in(
    *, session: Session, name: str, password: str, now: datetime, ttl_s: float
) -> tuple[User, str]:
    """Checks a password and opens a session; returns the user and the session secret."""
    user = store.user_named(session, name)
    password_hash = user.password_hash if user is not None else _UNKNOWN_USER_HASH
    session.rollback()  # the read ends: no connection is held while the password is checked
    if not _password_matches(password_hash, password) or user is None:
        raise Unauthenticated("wrong name or password", field="password")
    token = new_secret("hs")
    expires_at = now + timedelta(seconds=ttl_s)
    row = StaffSession(user_id=user.id, token_hash=hash_token(token), created_at=now,
                       expires_at=expires_at)  # fmt: skip
    store.add(session, row)
    session.commit()
    return user, token


def purge_expired_sessions(*, session: Session, now: datetime) -> int:
    """Deletes the sessions that have expired; how many (the sweep calls it)."""
    return store.purge_expired(session, now)


def sign_out(*, session: Session, token: str) -> None:
    """Ends the session with this secret, if any."""
    if store.end_session(session, hash_token(token)):
        session.commit()


def principal_from_session(*, session: Session, token: str, now: datetime) -> Principal | None:
    """The signed-in user behind a session cookie, if it is valid and not expired."""
    row = store.session_user(session, hash_token(token))
    if row is None or row[1] <= now:
        return None
    user = row[0]
    return Principal(kind="user", id=user.id, name=user.name, is_admin=user.is_admin)


def principal_from_key(*, session: Session, key: str) -> Principal | None:
    """The API key with this secret, if one was issued."""
    row = store.api_key(session, hash_token(key))
    if row is None:
        return None
    return Principal(kind="api_key", id=row.id, name=row.name, is_admin=row.is_admin)


def require_admin(principal: Principal) -> None:
    """Refuses callers that are not administrators."""
    if not principal.is_admin:
        raise Forbidden("this call needs an administrator")


def _password_matches(password_hash: str, password: str) -> bool:
    """Whether the password is the hash's, checked on the password-check thread."""
    return _CHECKER.submit(_verify, password_hash, password).result()


def _verify(password_hash: str, password: str) -> bool:
    try:
        return _HASHER.verify(password_hash, password)
    except (VerificationError, InvalidHashError):
        return False


def _add_unique(session: Session, row: User | ApiKey, message: str) -> None:
    """Adds a new row, turning a uniqueness violation into a 409."""
    try:
        store.add(session, row)
    except IntegrityError as exc:
        session.rollback()
        raise Conflict(message, field="name", code="duplicate") from exc
