"""Who may try a password now: failed attempts per user name and per address, each past its
allowance locked out for a doubling while (429 with `Retry-After`), and one password check at a
time, so neither guessing nor a flood of attempts takes the robots' processor."""

from __future__ import annotations

import asyncio
import threading
from collections import OrderedDict
from collections.abc import AsyncIterator, Callable, Iterator
from contextlib import asynccontextmanager, contextmanager
from dataclasses import dataclass
from datetime import datetime, timedelta

from server.services.errors import TooManyAttempts, Unauthenticated

PER_USER = 5  # failed attempts on one name before the backoff starts
PER_ADDRESS = 20  # failed attempts from one address before the backoff starts
MAX_LOCK_S = 900.0
FORGET_AFTER = timedelta(minutes=15)  # a key with no failure for this long starts afresh
MAX_KEYS = 10_000  # keys remembered at most (the oldest are forgotten first)
CHECK_WAIT_S = 0.5  # how long an attempt waits for the one password check under way


@dataclass
class Failures:
    """One key's failed attempts: how many, and when the last was."""

    count: int
    last: datetime


class SignInGuard:
    """Counts failed sign-ins and says when the next attempt may be made."""

    def __init__(self, clock: Callable[[], datetime]) -> None:
        self._clock, self._lock, self._checking = clock, threading.Lock(), threading.Lock()
        self._turn = asyncio.Lock()  # the event loop's side of `_checking`
        self._failures: OrderedDict[tuple[str, str], Failures] = OrderedDict()

    @asynccontextmanager
    async def turn(self, *, name: str, address: str) -> AsyncIterator[None]:
        """On the event loop, before a worker thread is taken: refuses an attempt while a key is
        locked out, and waits (holding no thread) for the check under way; the body then runs
        `attempt` in a thread. A flood of attempts so holds one worker thread at most, which
        would otherwise contend for the interpreter with the robots' writer."""
        self._refuse_if_locked(_keys(name, address), self._clock())
        try:
            await asyncio.wait_for(self._turn.acquire(), CHECK_WAIT_S)
        except TimeoutError:
            raise _busy() from None
        try:
            yield
        finally:
            self._turn.release()

    @contextmanager
    def attempt(self, *, name: str, address: str) -> Iterator[None]:
        """Refuses the attempt while a key is locked out or another check runs; counts it as a
        failure if the body refuses the password (Unauthenticated)."""
        now, keys = self._clock(), _keys(name, address)
        self._refuse_if_locked(keys, now)
        if not self._checking.acquire(timeout=CHECK_WAIT_S):
            raise _busy()
        try:
            yield
        except Unauthenticated:
            self._count(keys, now)
            raise
        else:
            self._forget(keys[0])
        finally:
            self._checking.release()

    def _refuse_if_locked(self, keys: list[tuple[str, str]], now: datetime) -> None:
        with self._lock:
            wait = max(self._wait_s(key, now) for key in keys)
        if wait > 0:
            raise TooManyAttempts("too many failed sign-ins; wait before trying again", wait)

    def _wait_s(self, key: tuple[str, str], now: datetime) -> float:
        """Seconds until the key may try again (0: now)."""
        failures = self._failures.get(key)
        allowance = PER_USER if key[0] == "user" else PER_ADDRESS
        if failures is None or failures.count < allowance:
            return 0.0
        lock_s = min(2.0 ** (failures.count - allowance), MAX_LOCK_S)
        return max(0.0, (failures.last - now).total_seconds() + lock_s)

    def _count(self, keys: list[tuple[str, str]], now: datetime) -> None:
        with self._lock:
            for key in keys:
                failures = self._failures.pop(key, None)
                if failures is None or now - failures.last > FORGET_AFTER:
                    failures = Failures(0, now)
                self._failures[key] = Failures(failures.count + 1, now)
            while len(self._failures) > MAX_KEYS:
                self._failures.popitem(last=False)

    def _forget(self, key: tuple[str, str]) -> None:
        with self._lock:
            self._failures.pop(key, None)


def _keys(name: str, address: str) -> list[tuple[str, str]]:
    return [("user", name.casefold()), ("address", address)]


def _busy() -> TooManyAttempts:
    return TooManyAttempts("another sign-in is being checked; retry shortly", 1)
