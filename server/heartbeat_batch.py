"""One batch of the lean path's reports (state reports, idle robots' trip requests, and on
SQLite beacons), stored in one session, each with its own outcome. The writers decide where
and when a batch runs: PostgreSQL's on a thread of its own (`server/heartbeats.py`), SQLite's
on the event loop (`server/heartbeats_sqlite.py`)."""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime
from typing import Any

from server.protocol import StateReport, TripNone, TripStart
from server.schemas import robot_row_message
from server.services import events
from server.services.errors import DomainError
from server.services.heartbeat import idle_polls, store_states
from server.services.lean_beacon import lean_beacon
from server.services.trip_poll import trip_polls

MAX_BATCH = 64  # reports per transaction: bounds how long other writers wait behind one


@dataclass
class Pending:
    """One report waiting for its batch, and the future its request awaits."""

    kind: str  # "state" | "beacon" | "poll" (a robot's `request_trip`)
    robot_id: int
    token: str
    report: Any
    now: datetime
    future: asyncio.Future


class LeanWriter:
    """The calls both writers take: each queues a `Pending` through `_submit` and awaits it."""

    async def poll(self, robot_id: int, token: str, now: datetime) -> TripStart | TripNone | None:
        """A `request_trip` answered here: an idle robot while nothing is queued (`none`), a
        robot on a trip whose request changes nothing (its leg, or `none` while it waits at a
        dock); None for the full path."""
        return await self._submit("poll", robot_id, token, None, now)

    async def store(self, robot_id: int, token: str, report: StateReport, now: datetime) -> bool:
        """A state report: True once committed here, False if it needs the full path."""
        return bool(await self._submit("state", robot_id, token, report, now))

    async def _submit(
        self, kind: str, robot_id: int, token: str, report: Any, now: datetime
    ) -> Any:
        raise NotImplementedError


class OwnConnection:
    """A writer's own connection: opened when first needed, and again after a failure."""

    def __init__(self, app: Any, connect: Callable[[], Any]) -> None:
        self._app, self._connect, self._connection = app, connect, None

    def session(self) -> Any:
        """A session for one batch, on the connection."""
        if self._connection is None or self._connection.invalidated:
            self.drop()
            self._connection = self._connect()
        return self._app.state.session_factory(bind=self._connection)

    def drop(self) -> None:
        """Closes the connection (quietly: it may be broken); the next session opens another."""
        if self._connection is not None:
            with contextlib.suppress(Exception):
                self._connection.close()
            self._connection = None


def write_batch(app: Any, session: Any, batch: list[Pending], outcomes: dict[int, Any]) -> None:
    """Stores the batch in `session` (the caller commits): the outcome of each item, by `id`,
    into `outcomes` as it is stored (True/False for a state, an answer or None for a poll or a
    beacon, a DomainError for the robot's own mistake; None or False send it to the full path)."""
    view = app.state.map_cache.view(session)
    for segment in _segments(batch):
        _segment(app, session, view, segment, outcomes)


def _segment(app: Any, session: Any, view: Any, items: list[Pending], outcomes: dict) -> None:
    """The outcomes of items of distinct robots: states and polls in one statement each."""
    states = [item for item in items if item.kind == "state" and _checked(item, view, outcomes)]
    audience = app.state.bus.has_audience  # whole rows are for the stream only
    stored = store_states(
        session.connection(),
        [(i.robot_id, i.token, i.report, i.now) for i in states],
        whole_rows=audience,
    )
    for item in states:
        outcomes[id(item)] = _publish(session, stored.get(item.robot_id), audience)
    polls = [(i.robot_id, i.token, i.now) for i in items if i.kind == "poll"]
    idle = idle_polls(session.connection(), polls)
    settings = app.state.settings
    waiting = TripNone(retry_after_s=settings.retry_after_s)
    on_trips = [poll for poll in polls if poll[0] not in idle]
    answers = trip_polls(session.connection(), on_trips, settings) | dict.fromkeys(idle, waiting)
    for item in items:
        if item.kind == "poll":
            outcomes[id(item)] = answers.get(item.robot_id)
        elif item.kind == "beacon":
            outcomes[id(item)] = _beacon(app, session, view, item)


def _beacon(app: Any, session: Any, view: Any, item: Pending) -> Any:
    """A beacon's instruction, its DomainError, or None for the full path."""
    args = {"connection": session.connection(), "robot_id": item.robot_id}
    try:
        found = lean_beacon(**args, token=item.token, report=item.report, view=view, now=item.now)
    except DomainError as exc:
        return exc
    if found is None:
        return None
    _publish(session, found[1], app.state.bus.has_audience)
    return found[0]


def _publish(session: Any, row: dict | None, audience: bool) -> bool:
    """Queues the stream message of a stored robot row if anyone follows the stream (the row is
    then whole); whether there was a row."""
    if row is not None and audience:
        events.publish(session, "robot", robot_row_message(row))
    return row is not None


def _checked(item: Pending, view: Any, outcomes: dict[int, Any]) -> bool:
    """Whether a state report's beacon is on the map (else its error is its outcome)."""
    try:
        if item.report.last_beacon is not None:
            view.check_node(item.report.last_beacon, "last_beacon")
    except DomainError as exc:
        outcomes[id(item)] = exc
        return False
    return True


def beacons_first(batch: list[Pending]) -> tuple[list[Pending], list[Pending]]:
    """The batch's beacons (of robots with nothing else in the batch), then the rest in order:
    the beacons are committed and answered in a transaction of their own, first, so that a
    robot waiting for its instruction (SQLite, where the writer takes beacons too) does not
    wait for the batch's heartbeats as well."""
    seen: dict[int, int] = {}
    for item in batch:
        seen[item.robot_id] = seen.get(item.robot_id, 0) + 1
    first = [item for item in batch if item.kind == "beacon" and seen[item.robot_id] == 1]
    chosen = {id(item) for item in first}
    return first, [item for item in batch if id(item) not in chosen]


def _segments(batch: list[Pending]) -> list[list[Pending]]:
    """The batch cut, in order, into runs in which no robot appears twice: within a run the
    reports touch distinct rows, so storing them together keeps each robot's order."""
    segments: list[list[Pending]] = [[]]
    robots: set[int] = set()
    for item in batch:
        if item.robot_id in robots:
            segments.append([])
            robots.clear()
        segments[-1].append(item)
        robots.add(item.robot_id)
    return segments


def settle_all(settled: list[tuple[asyncio.Future, Any]]) -> None:
    """Answers each request (on the loop): its result, or its exception."""
    for future, outcome in settled:
        if future.done():
            continue
        if isinstance(outcome, BaseException):
            future.set_exception(outcome)
        else:
            future.set_result(outcome)
