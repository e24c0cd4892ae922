"""Group commit for heartbeats: one writer thread stores the pending state reports (and idle
robots' trip requests while nothing is queued) of many robots in one transaction; each request
is answered once its report is committed."""

from __future__ import annotations

import asyncio
import queue
import threading
from dataclasses import dataclass
from datetime import datetime
from types import SimpleNamespace
from typing import Any

from server.protocol import BeaconAnswer, BeaconReport, StateReport
from server.schemas import robot_read
from server.services import events
from server.services.errors import DomainError
from server.services.heartbeat import lean_heartbeat, lean_idle_poll, queue_is_empty
from server.services.lean_beacon import lean_beacon

MAX_BATCH = 64  # reports per transaction: bounds how long other writers wait behind one


@dataclass
class _Pending:
    kind: str  # "state" | "beacon" | "poll" (an idle robot's `request_trip`)
    robot_id: int
    token: str
    report: Any
    now: datetime
    future: asyncio.Future


class HeartbeatWriter:
    """Stores heartbeats on the lean path in batches, on one thread that lives with the app."""

    def __init__(self, app: Any, loop: asyncio.AbstractEventLoop) -> None:
        self._app, self._loop = app, loop
        self._queue: queue.SimpleQueue[_Pending | None] = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._run, name="hermes-heartbeats", daemon=True)
        self._thread.start()

    async def poll(self, robot_id: int, token: str, now: datetime) -> bool:
        """An idle robot's `request_trip`: True if answered `none` here (nothing is queued)."""
        return await self._submit("poll", robot_id, token, None, now)

    async def store(self, robot_id: int, token: str, report: StateReport, now: datetime) -> bool:
        """A state report: True once committed here, False if it needs the full path."""
        return await self._submit("state", robot_id, token, report, now)

    async def beacon(
        self, robot_id: int, token: str, report: BeaconReport, now: datetime
    ) -> BeaconAnswer | None:
        """A beacon report: the instruction once committed here, None for the full path."""
        return await self._submit("beacon", robot_id, token, report, now)

    async def _submit(
        self, kind: str, robot_id: int, token: str, report: Any, now: datetime
    ) -> Any:
        future = self._loop.create_future()
        self._queue.put(_Pending(kind, robot_id, token, report, now, future))
        return await future

    def close(self) -> None:
        """Finishes the queued reports and stops the thread."""
        self._queue.put(None)
        self._thread.join(10)

    def _run(self) -> None:
        while (batch := self._take()) is not None:
            self._write(batch)

    def _take(self) -> list[_Pending] | None:
        first = self._queue.get()
        if first is None:
            return None
        batch = [first]
        while len(batch) < MAX_BATCH:
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                break
            if item is None:
                self._queue.put(None)
                break
            batch.append(item)
        return batch

    def _write(self, batch: list[_Pending]) -> None:
        """One transaction for the batch; each request gets its own outcome."""
        outcomes: list[Any] = []
        try:
            with self._app.state.session_factory() as session:
                view = self._app.state.map_cache.view(session)
                idle = any(item.kind == "poll" for item in batch) and queue_is_empty(
                    session.connection()
                )
                for item in batch:
                    outcomes.append(self._one(session, view, item, idle))
                session.commit()
        except Exception as exc:  # the database failed: every request in the batch hears it
            outcomes = [exc] * len(batch)
        for item, outcome in zip(batch, outcomes, strict=True):
            self._loop.call_soon_threadsafe(_settle, item.future, outcome)

    def _one(self, session: Any, view: Any, item: _Pending, queue_empty: bool) -> Any:
        """One report's outcome (a DomainError is handed back to its own request)."""
        connection = session.connection()
        args = {"connection": connection, "robot_id": item.robot_id, "token": item.token}
        if item.kind == "poll":
            return queue_empty and lean_idle_poll(**args, now=item.now)
        try:
            if item.kind == "state":
                row = lean_heartbeat(**args, report=item.report, view=view, now=item.now)
                answer = row is not None
            else:
                found = lean_beacon(**args, report=item.report, view=view, now=item.now)
                answer, row = found if found is not None else (None, None)
        except DomainError as exc:
            return exc
        if row is not None and self._app.state.bus.subscriber_count:
            payload = robot_read(SimpleNamespace(**row)).model_dump(mode="json")
            events.publish(session, "robot", payload)
        return answer


def _settle(future: asyncio.Future, outcome: Any) -> None:
    if future.done():
        return
    if isinstance(outcome, BaseException):
        future.set_exception(outcome)
    else:
        future.set_result(outcome)
