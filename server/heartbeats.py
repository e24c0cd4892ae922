"""Group commit for heartbeats: a writer thread stores the pending state reports (and idle
robots' trip requests while nothing is queued) of many robots in one transaction (on
PostgreSQL, in a few statements that each stand alone, in autocommit); each request is answered
once its report is committed. On SQLite the writer takes beacons too; on PostgreSQL they run on
the event loop (`server/beacons_pg.py`), and an instruction never waits behind a batch."""

from __future__ import annotations

import asyncio
import contextlib
import queue
import threading
from dataclasses import dataclass
from datetime import datetime
from typing import Any

from server.protocol import BeaconAnswer, BeaconReport, StateReport, TripNone, TripStart
from server.schemas import robot_row_message
from server.services import events
from server.services.errors import DomainError
from server.services.heartbeat import idle_polls, store_states
from server.services.lean_beacon import lean_beacon
from server.services.trip_poll import trip_polls

MAX_BATCH = 64  # reports per transaction: bounds how long other writers wait behind one


@dataclass
class _Pending:
    kind: str  # "state" | "beacon" | "poll" (a robot's `request_trip`)
    robot_id: int
    token: str
    report: Any
    now: datetime
    future: asyncio.Future


class HeartbeatWriter:
    """Stores heartbeats on the lean path in batches, on one thread that lives with the app."""

    def __init__(
        self,
        app: Any,
        loop: asyncio.AbstractEventLoop,
        name: str = "hermes-heartbeats",
    ) -> None:
        self._app, self._loop = app, loop
        # On PostgreSQL a writer keeps its own connection (no pool checkout and ping per
        # batch); SQLite's one connection is shared with the full path, so it is borrowed.
        self._own_connection = app.state.engine.dialect.name != "sqlite"
        self._connection: Any = None
        self._queue: queue.SimpleQueue[_Pending | None] = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    async def poll(self, robot_id: int, token: str, now: datetime) -> TripStart | TripNone | None:
        """A `request_trip` answered here: an idle robot while nothing is queued (`none`), a
        robot on a trip whose request changes nothing (its leg, or `none` while it waits at a
        dock); None for the full path."""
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
            for part in _beacons_first(batch):
                if part:
                    self._write(part)
        self._drop_connection()

    def _session(self) -> Any:
        """A session for one batch, on the writer's own connection where it keeps one."""
        if not self._own_connection:
            return self._app.state.session_factory()
        if self._connection is None or self._connection.invalidated:
            self._drop_connection()
            # in autocommit: each statement is its own transaction, with no BEGIN and COMMIT
            # round trips (the lean statements on PostgreSQL are written to stand alone)
            self._connection = self._app.state.engine.connect().execution_options(
                isolation_level="AUTOCOMMIT"
            )
        return self._app.state.session_factory(bind=self._connection)

    def _drop_connection(self) -> None:
        if self._connection is not None:
            with contextlib.suppress(Exception):
                self._connection.close()
            self._connection = None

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
        """One transaction for the batch (on PostgreSQL, one per statement); each request
        gets its own outcome."""
        outcomes: dict[int, Any] = {}
        try:
            with self._session() as session:
                view = self._app.state.map_cache.view(session)
                for segment in _segments(batch):
                    self._segment(session, view, segment, outcomes)
                session.commit()
        except Exception as exc:  # the database failed: the requests not yet stored hear it
            # (in autocommit, what a statement stored stands; in a transaction, nothing does)
            stored = outcomes if self._own_connection else {}
            outcomes = {id(item): stored.get(id(item), exc) for item in batch}
            self._drop_connection()  # the next batch starts on a fresh one
        settled = [(item.future, outcomes[id(item)]) for item in batch]
        self._loop.call_soon_threadsafe(_settle_all, settled)  # one wake-up of the loop

    def _segment(
        self, session: Any, view: Any, items: list[_Pending], outcomes: dict[int, Any]
    ) -> None:
        """The outcomes of items of distinct robots, into `outcomes` as each is stored:
        states and polls in one statement each."""
        states = [item for item in items if item.kind == "state" and _checked(item, view, outcomes)]
        audience = self._app.state.bus.has_audience  # whole rows are for the stream only
        stored = store_states(
            session.connection(),
            [(i.robot_id, i.token, i.report, i.now) for i in states],
            whole_rows=audience,
        )
        for item in states:
            row = stored.get(item.robot_id)
            outcomes[id(item)] = self._publish(session, row, audience)
        polls = [(i.robot_id, i.token, i.now) for i in items if i.kind == "poll"]
        idle = idle_polls(session.connection(), polls)
        settings = self._app.state.settings
        waiting = TripNone(retry_after_s=settings.retry_after_s)
        on_trips = [poll for poll in polls if poll[0] not in idle]
        answers = trip_polls(session.connection(), on_trips, settings) | dict.fromkeys(
            idle, waiting
        )
        for item in items:
            if item.kind == "poll":
                outcomes[id(item)] = answers.get(item.robot_id)
            elif item.kind == "beacon":
                outcomes[id(item)] = self._beacon(session, view, item)

    def _beacon(self, session: Any, view: Any, item: _Pending) -> Any:
        """A beacon's instruction, its DomainError, or None for the full path."""
        args = {"connection": session.connection(), "robot_id": item.robot_id}
        try:
            found = lean_beacon(
                **args,
                token=item.token,
                report=item.report,
                view=view,
                now=item.now,
            )
        except DomainError as exc:
            return exc
        if found is None:
            return None
        self._publish(session, found[1], self._app.state.bus.has_audience)
        return found[0]

    def _publish(self, session: Any, row: dict | None, audience: bool) -> bool:
        """Queues the stream message of a stored robot row if anyone follows the stream (the
        row is then whole); whether there was a row."""
        if row is not None and audience:
            events.publish(session, "robot", robot_row_message(row))
        return row is not None


def _checked(item: _Pending, view: Any, outcomes: dict[int, Any]) -> bool:
    """Whether a state report's beacon is on the map (else its error is its outcome)."""
    try:
        if item.report.last_beacon is not None:
            view.check_node(item.report.last_beacon, "last_beacon")
    except DomainError as exc:
        outcomes[id(item)] = exc
        return False
    return True


def _beacons_first(batch: list[_Pending]) -> tuple[list[_Pending], list[_Pending]]:
    """The batch's beacons (of robots with nothing else in the batch), then the rest in order:
    the beacons are committed and answered in a transaction of their own, first, so that a
    robot waiting for its instruction (SQLite, where this writer takes beacons too) does not
    wait for the batch's heartbeats as well."""
    seen: dict[int, int] = {}
    for item in batch:
        seen[item.robot_id] = seen.get(item.robot_id, 0) + 1
    first = [item for item in batch if item.kind == "beacon" and seen[item.robot_id] == 1]
    chosen = {id(item) for item in first}
    return first, [item for item in batch if id(item) not in chosen]


def _segments(batch: list[_Pending]) -> list[list[_Pending]]:
    """The batch cut, in order, into runs in which no robot appears twice: within a run the
    reports touch distinct rows, so storing them together keeps each robot's order."""
    segments: list[list[_Pending]] = [[]]
    robots: set[int] = set()
    for item in batch:
        if item.robot_id in robots:
            segments.append([])
            robots.clear()
        segments[-1].append(item)
        robots.add(item.robot_id)
    return segments


def _settle_all(settled: list[tuple[asyncio.Future, Any]]) -> None:
    for future, outcome in settled:
        _settle(future, outcome)


def _settle(future: asyncio.Future, outcome: Any) -> None:
    if future.done():
        return
    if isinstance(outcome, BaseException):
        future.set_exception(outcome)
    else:
        future.set_result(outcome)
