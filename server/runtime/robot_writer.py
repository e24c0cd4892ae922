"""The one writer of robots' calls: what arrives while a batch is written forms the next batch,
written on one thread of its own (at most `MAX_BATCH` calls per transaction, beacons first in a
transaction of their own, so that a robot waiting for its instruction does not also wait for
the batch's heartbeats). The fleet's jobs (a submission and its assignment) are written one at
a time on a second thread, so that neither waits for the other's transaction (on PostgreSQL;
SQLite's one connection still takes them in turn). The requests await their answers on the
event loop."""

from __future__ import annotations

import asyncio
import logging
from collections import Counter, deque
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from sqlalchemy.exc import OperationalError
from sqlalchemy.exc import TimeoutError as PoolTimeout

from server.services.errors import Busy
from server.services.robot_calls import Call, run_batch

log = logging.getLogger("hermes.server")
MAX_BATCH = 64  # calls per transaction: bounds how long other writers wait behind one
MAX_WAITING = 5_000  # calls queued at most; past it the server is overloaded (503)


class RobotWriter:
    """Queues calls, writes them in batches on its threads, and answers each request."""

    def __init__(self, app: Any, *, max_waiting: int = MAX_WAITING) -> None:
        self._app, self._max_waiting = app, max_waiting
        self._lanes = {name: _Lane(name, self._write) for name in ("robots", "jobs")}
        self._closed = False

    async def run(self, call: Call) -> Any:
        """The call's answer once its batch is committed (its DomainError or the database's
        error is raised; Busy when too many calls wait already)."""
        lane = self._lanes["robots" if call.robot_id is not None else "jobs"]
        if self._closed or len(lane.waiting) >= self._max_waiting:
            raise Busy("the server is busy; retry shortly")
        return await lane.run(call)

    async def close(self) -> None:
        """Answers what is queued, then stops the threads."""
        self._closed = True
        for lane in self._lanes.values():
            await lane.close()

    def _write(self, calls: list[Call]) -> list[Any]:
        """The calls' outcomes; if the batch fails, each call alone (one robot's fault stays
        its own), unless the database is busy or gone (then every call hears so)."""
        try:
            return self._transaction(calls)
        except Exception as exc:
            if len(calls) == 1 or _unavailable(exc):
                return [exc] * len(calls)
            log.warning("a batch of %d robot calls failed (%s); writing them one by one",
                        len(calls), exc)  # fmt: skip
            return [self._alone(call) for call in calls]

    def _alone(self, call: Call) -> Any:
        try:
            return self._transaction([call])[0]
        except Exception as exc:
            return exc

    def _transaction(self, calls: list[Call]) -> list[Any]:
        state = self._app.state
        with state.session_factory() as session:
            return run_batch(session, state.map_cache, calls)


class _Lane:
    """One queue of calls and the thread that writes them, a batch at a time."""

    def __init__(self, name: str, write: Callable[[list[Call]], list[Any]]) -> None:
        self.waiting: deque[tuple[Call, asyncio.Future]] = deque()
        self._write = write
        self._thread = ThreadPoolExecutor(1, thread_name_prefix=f"hermes-{name}")
        self._writing: asyncio.Task | None = None

    async def run(self, call: Call) -> Any:
        """The call's outcome, once the batch it joins is written."""
        future = asyncio.get_running_loop().create_future()
        self.waiting.append((call, future))
        if self._writing is None:
            self._writing = asyncio.create_task(self._write_all())
        return await future

    async def close(self) -> None:
        """Writes what is queued, then stops the thread."""
        if self._writing is not None:
            await self._writing
        self._thread.shutdown(wait=True)

    async def _write_all(self) -> None:
        """Writes batches until nothing waits; the loop runs while each one is written."""
        loop = asyncio.get_running_loop()
        try:
            while self.waiting:
                count = min(MAX_BATCH, len(self.waiting))
                batch = [self.waiting.popleft() for _ in range(count)]
                for part in parts(batch):
                    if part:
                        calls = [call for call, _future in part]
                        outcomes = await loop.run_in_executor(self._thread, self._write, calls)
                        _settle(part, outcomes)
        finally:
            self._writing = None


def parts(batch: list[tuple[Call, Any]]) -> list[list]:
    """The batch's transactions, in order: its beacons (of robots with nothing else in the
    batch), the other robot calls, then each job of the fleet's on its own (a job commits as
    it goes, so it never shares a transaction that might be written again call by call)."""
    robots = [item for item in batch if item[0].robot_id is not None]
    jobs = [[item] for item in batch if item[0].robot_id is None]
    return [*beacons_first(robots), *jobs]


def beacons_first(batch: list[tuple[Call, Any]]) -> tuple[list, list]:
    """The batch's beacons (of robots with nothing else in the batch), then the rest in order."""
    per_robot = Counter(call.robot_id for call, _future in batch)
    first = [item for item in batch if item[0].beacon and per_robot[item[0].robot_id] == 1]
    chosen = {id(item) for item in first}
    return first, [item for item in batch if id(item) not in chosen]


def _unavailable(exc: Exception) -> bool:
    """Whether the database is busy or unreachable (no use trying each call again)."""
    return isinstance(exc, PoolTimeout | OperationalError)


def _settle(part: list[tuple[Call, asyncio.Future]], outcomes: list[Any]) -> None:
    """Answers each request: its result, or its exception."""
    for (_call, future), outcome in zip(part, outcomes, strict=True):
        if future.done():
            continue
        if isinstance(outcome, BaseException):
            future.set_exception(outcome)
        else:
            future.set_result(outcome)
