"""Who may write to the SQLite file now: the event loop's lean writer or a thread on the pool.

SQLite has one writer at a time. The app's pool keeps one connection, which the worker threads
of the full path queue for; the lean path's writer (`server/heartbeats_sqlite.py`) runs on the
event loop with a connection of its own, and must never block the loop while a thread writes.
The gate is held by the thread from the pool connection's checkout to its checkin (every
transaction on it lies in between), and by the loop writer for each of its transactions, which
it waits for without blocking the loop (`await acquire()`). The loop comes first: a thread asks
only while no loop writer is waiting, and a thread that lets go hands the gate straight to a
waiting loop writer.

Code on the loop's own thread that uses the pool directly (a test setting up rows, say) waits
like a thread, but only for a holder, never for the loop writer, which cannot run meanwhile."""

from __future__ import annotations

import asyncio
import threading
from collections import deque
from typing import Any

from sqlalchemy import event
from sqlalchemy.engine import Engine


class WriteGate:
    """A lock shared by threads (blocking) and one event loop (awaiting, served first)."""

    def __init__(self, loop: asyncio.AbstractEventLoop) -> None:
        self._loop, self._loop_thread = loop, threading.get_ident()
        self._cond = threading.Condition()
        self._held = False
        self._waiters: deque[asyncio.Future] = deque()  # the loop's, in order
        self._blocked_on_loop_thread = 0  # the loop's thread, waiting in `acquire_blocking`

    async def acquire(self, timeout_s: float | None = None) -> None:
        """Waits for the gate on the loop (first in line before any thread); TimeoutError
        after `timeout_s`."""
        with self._cond:
            if not self._held:
                self._held = True
                return
            waiter = self._loop.create_future()
            self._waiters.append(waiter)
        try:
            await asyncio.wait_for(waiter, timeout_s)
        except BaseException:  # timed out or cancelled: out of the line, or pass the gate on
            with self._cond:
                handed = waiter.done() and not waiter.cancelled()
                if not handed and waiter in self._waiters:
                    self._waiters.remove(waiter)
            if handed:
                self.release()
            raise

    def acquire_blocking(self) -> None:
        """Waits for the gate on a thread (after the loop's waiters, unless on the loop's own
        thread, where they cannot run)."""
        on_loop = threading.get_ident() == self._loop_thread
        with self._cond:
            self._blocked_on_loop_thread += on_loop
            try:
                while self._held or (self._waiters and not on_loop):
                    self._cond.wait()
            finally:
                self._blocked_on_loop_thread -= on_loop
            self._held = True

    def release(self) -> None:
        """Lets go: to the first waiting loop writer, else to the threads."""
        with self._cond:
            if self._waiters and not self._blocked_on_loop_thread:
                self._hand_over(self._waiters.popleft())
                return
            self._held = False
            self._cond.notify_all()

    def _hand_over(self, waiter: asyncio.Future) -> None:
        """Gives the held gate to a loop waiter (called with the condition held)."""
        if threading.get_ident() == self._loop_thread:
            _wake(self, waiter)
        else:
            self._loop.call_soon_threadsafe(_wake, self, waiter)


def _wake(gate: WriteGate, waiter: asyncio.Future) -> None:
    if waiter.cancelled():  # its writer is gone: the gate goes on to the next in line
        gate.release()
    else:
        waiter.set_result(None)


def guard_pool(engine: Engine, gate: WriteGate) -> None:
    """Makes each checkout of the engine's pool hold `gate` until its checkin (also the checkin
    of a connection that was invalidated meanwhile, which the event reports without a record;
    it may come on another thread)."""
    out, lock = [0], threading.Lock()

    @event.listens_for(engine, "checkout")
    def _checkout(_dbapi: Any, _record: Any, _proxy: Any) -> None:
        gate.acquire_blocking()
        with lock:
            out[0] += 1

    @event.listens_for(engine, "checkin")
    def _checkin(_dbapi: Any, _record: Any) -> None:
        with lock:
            if out[0] == 0:
                return
            out[0] -= 1
        gate.release()
