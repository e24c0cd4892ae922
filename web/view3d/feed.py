"""Follows the server's stream in a thread of its own, keeping a fleet state; reconnects."""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import threading
from collections.abc import Callable
from typing import Any

import httpx

from server.protocol import API_PREFIX
from web.view3d.api import problem_of, staff_headers
from web.view3d.fleet import FleetState, apply_event, disconnected, from_snapshot, with_map
from web.view3d.sse import decode_stream

log = logging.getLogger(__name__)
STREAM_KINDS = "robot,delivery,trip"
READ_TIMEOUT_S = 45.0  # the server pings every 15 s: three missed pings mean the link is dead


def backoff_s(attempt: int, first_s: float = 0.5, cap_s: float = 10.0) -> float:
    """The wait before reconnecting after `attempt` failures in a row: doubling, capped."""
    return min(cap_s, first_s * 2.0**attempt)


class StreamRefused(Exception):
    """The server answered the stream request with an error."""


class FleetFeed:
    """The fleet state from `GET /api/v1/stream`, with a snapshot of the lists on each connect."""

    def __init__(
        self, server_url: str, key: str | None, on_change: Callable[[FleetState], None],
        map_poll_s: float = 5.0, initial: FleetState | None = None,
    ) -> None:
        self.server_url, self.map_poll_s = server_url.rstrip("/"), map_poll_s
        self.state = initial or FleetState()
        self._headers, self._on_change = staff_headers(key), on_change
        self._changed, self._lifecycle = threading.Condition(), threading.Lock()
        self._stopping = False
        self._failures = 0
        self._loop: asyncio.AbstractEventLoop | None = None
        self._task: asyncio.Task | None = None
        self._map_watch: asyncio.Task | None = None
        self._thread = threading.Thread(target=self._run, name="hermes-view-feed", daemon=True)

    def start(self) -> None:
        """Starts following the stream."""
        self._thread.start()

    def stop(self) -> None:
        """Stops following the stream and waits for the thread to end."""
        with self._lifecycle:
            self._stopping = True
            if self._task is not None and self._thread.is_alive():
                with contextlib.suppress(RuntimeError):  # the loop closed meanwhile
                    self._loop.call_soon_threadsafe(self._task.cancel)
        if self._thread.is_alive():
            self._thread.join(10)

    @property
    def alive(self) -> bool:
        """Whether the feed's thread is still running."""
        return self._thread.is_alive()

    def wait_for(self, predicate: Callable[[FleetState], bool], timeout_s: float) -> FleetState:
        """Blocks until the fleet state satisfies `predicate`; TimeoutError past the deadline."""
        with self._changed:
            if not self._changed.wait_for(lambda: predicate(self.state), timeout_s):
                raise TimeoutError(f"the view's fleet state never matched; last: {self.state}")
            return self.state

    def _run(self) -> None:
        with contextlib.suppress(asyncio.CancelledError):
            asyncio.run(self._main())

    async def _main(self) -> None:
        with self._lifecycle:
            if self._stopping:
                return
            self._loop, self._task = asyncio.get_running_loop(), asyncio.current_task()
        timeout = httpx.Timeout(10.0, read=READ_TIMEOUT_S)
        async with httpx.AsyncClient(
            base_url=self.server_url + API_PREFIX, headers=self._headers, timeout=timeout
        ) as client:
            self._map_watch = asyncio.create_task(self._watch_map(client))
            while True:
                problem = await self._session(client)
                delay = backoff_s(self._failures)
                self._failures += 1
                self._set(disconnected(self.state, f"{problem}; retrying in {delay:.1f} s"))
                await asyncio.sleep(delay)

    async def _watch_map(self, client: httpx.AsyncClient) -> None:
        """Tunnels closed and reopened show up within `map_poll_s` (the stream does not carry
        them; the map's revision says when to look)."""
        while True:
            await asyncio.sleep(self.map_poll_s)
            try:
                api_map = await _get(client, "/map")
            except (httpx.HTTPError, StreamRefused):
                continue  # the stream's own reconnects say what is wrong
            if api_map["revision"] != self.state.map_revision:
                self._set(with_map(self.state, api_map))

    async def _session(self, client: httpx.AsyncClient) -> str:
        """Follows one connection to its end; returns why it ended."""
        try:
            await self._follow(client)
        except StreamRefused as exc:
            return str(exc)
        except httpx.HTTPError as exc:
            return f"lost the stream of {self.server_url} ({type(exc).__name__}: {exc})"
        return "the server ended the stream"

    async def _follow(self, client: httpx.AsyncClient) -> None:
        async with client.stream("GET", "/stream", params={"types": STREAM_KINDS}) as answer:
            if answer.status_code != 200:
                await answer.aread()
                raise StreamRefused(problem_of(answer))
            async for kind, text in decode_stream(answer.aiter_lines()):
                if kind == "hello":
                    await self._connected(client, json.loads(text))
                else:
                    self._apply(kind, text)

    async def _connected(self, client: httpx.AsyncClient, hello: dict[str, Any]) -> None:
        """On each (re)connect: the lists as they are now, so nothing missed while away stays."""
        robots, deliveries, api_map = await asyncio.gather(
            _get(client, "/robots"), _get(client, "/deliveries"), _get(client, "/map")
        )
        self._failures = 0
        state = from_snapshot(apply_event(self.state, "hello", hello), robots, deliveries)
        self._set(with_map(state, api_map))

    def _apply(self, kind: str, text: str) -> None:
        try:
            self._set(apply_event(self.state, kind, json.loads(text)))
        except ValueError as exc:  # one bad event is skipped, not the end of the view
            log.warning("hermes view: skipped a %s event: %s", kind, exc)

    def _set(self, state: FleetState) -> None:
        """Draws the new state, then publishes it: a state waiters see is one on screen."""
        try:
            self._on_change(state)
        except Exception:  # a drawing bug is logged; the feed goes on following the stream
            log.exception("hermes view: could not draw the fleet")
        with self._changed:
            self.state = state
            self._changed.notify_all()


async def _get(client: httpx.AsyncClient, path: str) -> Any:
    answer = await client.get(path)
    if answer.status_code != 200:
        raise StreamRefused(problem_of(answer))
    return answer.json()
