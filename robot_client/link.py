"""The robot's connection to the dispatch server: HTTP calls that never block the control loop.

Every call is queued and sent by `pump()` as an asyncio task; its answer is picked up later by
`take_answers()`. Reports that matter (beacons, body events) go in order, each retried until the
server takes it, with capped exponential backoff and jitter from the robot's own generator;
`request_trip` honours the server's `retry_after_s`; the heartbeat sends only the latest state.
Time is the injected clock's (simulated time in a fleet run).
"""

from __future__ import annotations

import asyncio
import logging
import random
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import httpx

from robot_client.config import LinkConfig
from server.protocol import robot_path

log = logging.getLogger("hermes.robot")
RETRY_STATUS = {408, 425, 429, 500, 502, 503, 504}


class Link(Protocol):
    """Where a robot client sends its reports and gets its instructions: `ServerLink` (the
    dispatch server over HTTP), or any stand-in that plays the dispatcher (the experiments).

    Every call returns at once; `pump()` runs once per control period; `take_answers()` gives
    what was answered since, as (kind, answer, what was sent), the answers shaped as the
    server's (`../shared/docs/protocol.md`): kind `request_trip` -> `{"instruction": "start",
    "leg": {"to": NODE}, ...}` or `{"instruction": "none", "retry_after_s": S}`; kind `beacon`
    -> `{"instruction": I, "node": NODE, "next": NODE | None}`.
    """

    def request_trip(self, not_before_s: float = 0.0) -> None:
        """Asks for the next leg."""

    def report_beacon(self, beacon: str, rssi_dbm: float | None) -> None:
        """Reports a new closest beacon; its answer is the instruction there."""

    def report_event(self, kind: str, node: str | None = None, detail: str = "") -> None:
        """Reports a body event (docked, undocked, bumped, error)."""

    def report_state(self, state: dict) -> None:
        """Reports the robot's state (the heartbeat)."""

    def pump(self) -> None:
        """Sends what is due; returns at once."""

    def take_answers(self) -> list[tuple[str, dict, dict]]:
        """The answers that came since the last call."""


@dataclass
class Call:
    """One robot call waiting to be sent, or being sent."""

    kind: str  # request_trip | beacon | events | state
    body: dict
    due_s: float
    attempts: int = 0


class ServerLink:
    """One robot's calls to the server, queued, sent in the background and retried."""

    def __init__(self, client: httpx.AsyncClient, robot_id: int, token: str, config: LinkConfig,
                 rng: random.Random, clock: Callable[[], float]) -> None:
        self.client, self.robot_id, self.config = client, robot_id, config
        self.headers = {"Authorization": f"Bearer {token}"}
        self.rng, self.clock = rng, clock
        self.reports: deque[Call] = deque()  # beacons and events, in order
        self.trip: Call | None = None
        self.state: Call | None = None
        self.answers: deque[tuple[str, dict, dict]] = deque()
        self.busy: dict[str, asyncio.Task] = {}
        self.reachable = True
        self.failures = 0

    # ---- what the robot asks for ------------------------------------------------------------
    def request_trip(self, not_before_s: float = 0.0) -> None:
        """Asks for the next leg (once; answered as ('request_trip', answer, body))."""
        self.trip = Call("request_trip", {}, max(self.clock(), not_before_s))

    def report_beacon(self, beacon: str, rssi_dbm: float | None) -> None:
        """Reports a new closest beacon; the answer is its instruction."""
        body = {"beacon": beacon, "rssi_dbm": None if rssi_dbm is None else round(rssi_dbm, 1)}
        self.reports.append(Call("beacon", body, self.clock()))

    def report_event(self, kind: str, node: str | None = None, detail: str = "") -> None:
        """Reports a body event (docked, undocked, bumped, error)."""
        self.reports.append(Call("events", {"type": kind, "node": node, "detail": detail},
                                 self.clock()))

    def report_state(self, state: dict) -> None:
        """Sends this state as the heartbeat (replacing one not yet sent)."""
        self.state = Call("state", state, self.clock())

    # ---- sending ----------------------------------------------------------------------------
    def pump(self) -> None:
        """Starts every call that is due and whose lane is free; returns at once."""
        now = self.clock()
        if self.reports and "reports" not in self.busy and self.reports[0].due_s <= now:
            self._start("reports", self.reports[0])
        if self.trip is not None and "trip" not in self.busy and self.trip.due_s <= now:
            self._start("trip", self.trip)
        if self.state is not None and "state" not in self.busy and self.state.due_s <= now:
            self._start("state", self.state)

    def _start(self, lane: str, call: Call) -> None:
        self.busy[lane] = asyncio.get_running_loop().create_task(self._send(lane, call))

    async def _send(self, lane: str, call: Call) -> None:
        try:
            answer = await self._post(call)
        finally:
            self.busy.pop(lane, None)
        if answer is _RETRY:
            call.attempts += 1
            call.due_s = self.clock() + self.backoff_s(call.attempts)
            return
        self._done(lane, call)
        if answer is not None:
            self.answers.append((call.kind, answer, call.body))

    def _done(self, lane: str, call: Call) -> None:
        if lane == "reports" and self.reports and self.reports[0] is call:
            self.reports.popleft()
        elif lane == "trip" and self.trip is call:
            self.trip = None
        elif lane == "state" and self.state is call:
            self.state = None

    async def _post(self, call: Call):
        """The answer's JSON; _RETRY when the server is unreachable or briefly overloaded;
        None when it refused the call (logged: retrying would not help)."""
        try:
            response = await self.client.post(robot_path(self.robot_id, call.kind),
                                              json=call.body, headers=self.headers,
                                              timeout=self.config.timeout_s)
        except (httpx.TransportError, OSError, RuntimeError) as exc:
            return self._unreachable(call, f"{type(exc).__name__}: {exc}")
        if response.status_code in RETRY_STATUS:
            return self._unreachable(call, f"HTTP {response.status_code}")
        self.reachable, self.failures = True, 0
        if response.status_code != 200:
            log.error("robot %s: %s refused (%s): %s", self.robot_id, call.kind,
                      response.status_code, response.text[:200])
            return None
        return response.json()

    def _unreachable(self, call: Call, why: str):
        if self.reachable:
            log.warning("robot %s: server unreachable (%s); retrying", self.robot_id, why)
        self.reachable = False
        self.failures += 1
        return _RETRY

    def backoff_s(self, attempts: int) -> float:
        """The delay before retry `attempts`: doubling, capped, with +-jitter."""
        c = self.config
        base = min(c.backoff_max_s, c.backoff_first_s * 2 ** (attempts - 1))
        return base * (1.0 + c.backoff_jitter * (2.0 * self.rng.random() - 1.0))

    def take_answers(self) -> list[tuple[str, dict, dict]]:
        """The answers that arrived since the last call: (kind, answer, what was sent)."""
        out = list(self.answers)
        self.answers.clear()
        return out

    async def settle(self) -> None:
        """Waits for the calls under way (lock-step runs, shutting down)."""
        while self.busy:
            await asyncio.gather(*list(self.busy.values()), return_exceptions=True)

    @property
    def pending(self) -> int:
        """Calls waiting to be sent or answered."""
        return len(self.reports) + (self.trip is not None) + (self.state is not None)


_RETRY = object()
