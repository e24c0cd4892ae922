"""SQLite's lean path on the event loop: state reports, idle robots' trip requests and beacons,
stored in batches by the loop itself, on a connection of its own.

A writer thread here (PostgreSQL's design, `server/heartbeats.py`) costs a beacon three
hand-offs of the interpreter lock under load: the thread waking for it, the thread taking the
lock back after each SQLite call while the loop parses requests, the loop waking for the
answer. Each waits up to the interpreter's switch interval (5 ms). On the loop, a batch runs
from start to commit without a hand-off (SQLite's calls are local and short), and its futures
are settled where they are awaited.

Reports that arrive while a batch runs wait for the next one, formed of everything pending, at
most `MAX_BATCH`, beacons first in a transaction of their own, each part answered before the
next starts. The database's one writer is shared with the full path's worker threads through
a `WriteGate` (`server/write_gate.py`): the loop waits for it without blocking and goes first.
The connection waits for no other process: a write lock held elsewhere (a `hermes` command on
the same file) sends the batch's requests to the full path, which waits for it on a thread."""

from __future__ import annotations

import asyncio
from collections import deque
from datetime import datetime
from typing import Any

from sqlalchemy.exc import OperationalError

from server.db import make_engine
from server.heartbeat_batch import (
    MAX_BATCH,
    LeanWriter,
    OwnConnection,
    Pending,
    beacons_first,
    settle_all,
    write_batch,
)
from server.protocol import BeaconAnswer, BeaconReport
from server.write_gate import WriteGate


class LoopWriter(LeanWriter):
    """The lean path's writer on SQLite, on the event loop (see the module's docstring)."""

    def __init__(self, app: Any, gate: WriteGate) -> None:
        self._app, self._gate = app, gate
        self._engine = make_engine(app.state.settings.database_url, busy_timeout_ms=0)
        self._connection = OwnConnection(app, self._engine.connect)
        self._pending: deque[Pending] = deque()
        self._flushing: asyncio.Task | None = None
        self._closed = False

    async def beacon(
        self, robot_id: int, token: str, report: BeaconReport, now: datetime
    ) -> BeaconAnswer | None:
        """A beacon report: the instruction once committed here, None for the full path."""
        return await self._submit("beacon", robot_id, token, report, now)

    async def write_now(self, batch: list[Pending]) -> None:
        """Writes a batch as one transaction once the database is free, and settles its
        futures; if the full path holds it past the busy timeout, they go there instead."""
        try:
            await self._gate.acquire(self._app.state.settings.sqlite_busy_timeout_ms / 1000)
        except TimeoutError:
            settle_all([(item.future, None) for item in batch])
            return
        try:
            self._write(batch)
        finally:
            self._gate.release()

    async def close(self) -> None:
        """Answers what is pending, then closes the connection; later reports go to the full
        path."""
        self._closed = True
        if self._flushing is not None:
            await self._flushing
        self._connection.drop()
        self._engine.dispose()

    async def _submit(
        self, kind: str, robot_id: int, token: str, report: Any, now: datetime
    ) -> Any:
        if self._closed:
            return None
        future = asyncio.get_running_loop().create_future()
        self._pending.append(Pending(kind, robot_id, token, report, now, future))
        if self._flushing is None:
            self._flushing = asyncio.create_task(self._flush())
        return await future

    async def _flush(self) -> None:
        """Writes batches until nothing is pending, letting the loop run between them."""
        try:
            while self._pending:
                count = min(MAX_BATCH, len(self._pending))
                batch = [self._pending.popleft() for _ in range(count)]
                for part in beacons_first(batch):
                    if part:
                        await self.write_now(part)
                        await asyncio.sleep(0)  # its requests are answered before the next
        finally:
            self._flushing = None

    def _write(self, batch: list[Pending]) -> None:
        """One transaction for the batch; each request gets its own outcome, or the error (in
        one transaction, nothing of a failed batch stands)."""
        outcomes: dict[int, Any] = {}
        try:
            with self._connection.session() as session:
                write_batch(self._app, session, batch, outcomes)
                session.commit()
        except Exception as exc:
            elsewhere = isinstance(exc, OperationalError) and "locked" in str(exc)
            # another process writes: the full path waits for it; else the requests hear it
            outcomes = dict.fromkeys(map(id, batch), None if elsewhere else exc)
            if not elsewhere:
                self._connection.drop()  # the next batch starts on a fresh one
        settle_all([(item.future, outcomes[id(item)]) for item in batch])
