"""The event bus behind `GET /api/v1/stream`: committed changes fan out to every subscriber."""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Callable
from typing import Any

Message = tuple[str, dict[str, Any]]


class EventBus:
    """Delivers messages published from any thread to the asyncio queues of subscribers."""

    def __init__(self, queue_size: int = 1000) -> None:
        self._queue_size = queue_size
        self._subscribers: set[asyncio.Queue[Message | None]] = set()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._lock = threading.Lock()
        # Where this process's messages also go (the other server processes: stream_fanout).
        self.forward: Callable[[list[Message]], None] | None = None

    def bind(self, loop: asyncio.AbstractEventLoop) -> None:
        """Attaches the bus to the server's event loop."""
        self._loop = loop

    def subscribe(self) -> asyncio.Queue[Message | None]:
        """A new queue receiving every message published from now on."""
        queue: asyncio.Queue[Message | None] = asyncio.Queue(self._queue_size)
        with self._lock:
            self._subscribers.add(queue)
        return queue

    def unsubscribe(self, queue: asyncio.Queue[Message | None]) -> None:
        """Stops delivering to a queue."""
        with self._lock:
            self._subscribers.discard(queue)

    @property
    def subscriber_count(self) -> int:
        """How many streams are listening."""
        return len(self._subscribers)

    def publish(self, messages: list[Message]) -> None:
        """Hands messages to every subscriber (and the other processes); any thread may call it."""
        forward = self.forward
        if messages and forward is not None:
            forward(messages)
        self.publish_local(messages)

    def publish_local(self, messages: list[Message]) -> None:
        """Hands messages to this process's subscribers only; safe to call from any thread."""
        if not messages or not self._subscribers or self._loop is None or self._loop.is_closed():
            return
        try:
            running = asyncio.get_running_loop()
        except RuntimeError:
            running = None
        if running is self._loop:
            self._deliver(messages)
        else:
            self._loop.call_soon_threadsafe(self._deliver, messages)

    def close(self) -> None:
        """Ends every stream (each subscriber gets the end marker)."""
        with self._lock:
            queues = list(self._subscribers)
        for queue in queues:
            _put_dropping_oldest(queue, None)

    def _deliver(self, messages: list[Message]) -> None:
        with self._lock:
            queues = list(self._subscribers)
        for queue in queues:
            for message in messages:
                _put_dropping_oldest(queue, message)


def _put_dropping_oldest(queue: asyncio.Queue[Message | None], item: Message | None) -> None:
    """A slow subscriber loses its oldest messages rather than stalling the server."""
    if queue.full():
        queue.get_nowait()
    queue.put_nowait(item)
