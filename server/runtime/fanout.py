"""The live stream across server processes: PostgreSQL's LISTEN/NOTIFY.

Past one machine the server runs as several processes on one PostgreSQL database
(docs/architecture.md). Each process's event bus delivers its own committed changes to its own
subscribers; with fan-out on (`HERMES_STREAM_FANOUT=1`), every process also sends them on a
notification channel, and hands what the other processes sent to its subscribers, so a browser
sees the whole fleet whichever process it is connected to.

A sender thread batches messages into notifications (PostgreSQL caps a payload at 8,000 bytes;
a single message larger than that is logged and not shared), and a listener thread receives
them. Notifications carry the sending process's id, so no process delivers its own twice. A lost
connection is logged and reopened; what was sent meanwhile is not replayed (the stream is live,
not a log: the event log and the API hold the record).
"""

from __future__ import annotations

import contextlib
import json
import logging
import queue
import threading
import uuid

import psycopg
from sqlalchemy.engine import make_url

from server.runtime.stream import EventBus, Message

log = logging.getLogger("server.stream")

CHANNEL = "hermes_stream"
MAX_PAYLOAD = 7_900  # bytes; PostgreSQL's limit is 8,000
_RETRY_S = 1.0


def conninfo(database_url: str) -> str:
    """A libpq connection string for a SQLAlchemy PostgreSQL URL."""
    return make_url(database_url).set(drivername="postgresql").render_as_string(hide_password=False)


def payloads(origin: str, messages: list[Message]) -> list[str]:
    """The notification payloads carrying `messages`, each at most MAX_PAYLOAD bytes."""
    out: list[str] = []
    batch: list[list] = []
    for kind, data in messages:
        item = [kind, data]
        if len(_encode(origin, [item])) > MAX_PAYLOAD:
            log.warning("stream message too large to share with other processes: %s", kind)
            continue
        if batch and len(_encode(origin, [*batch, item])) > MAX_PAYLOAD:
            out.append(_encode(origin, batch))
            batch = []
        batch.append(item)
    if batch:
        out.append(_encode(origin, batch))
    return out


def _encode(origin: str, items: list[list]) -> str:
    return json.dumps({"o": origin, "m": items}, separators=(",", ":"), ensure_ascii=False)


class StreamFanout:
    """Shares a process's event bus with the other server processes on the same database."""

    def __init__(self, database_url: str, bus: EventBus, channel: str = CHANNEL) -> None:
        self.origin = uuid.uuid4().hex[:16]
        self._dsn, self._bus, self._channel = conninfo(database_url), bus, channel
        self._outbox: queue.SimpleQueue[list[Message] | None] = queue.SimpleQueue()
        self._stop = threading.Event()
        self._listening = threading.Event()
        self._threads = [
            threading.Thread(target=self._send_forever, name="hermes-fanout-send", daemon=True),
            threading.Thread(target=self._listen_forever, name="hermes-fanout-listen", daemon=True),
        ]

    def start(self, timeout_s: float = 10.0) -> None:
        """Starts both threads; returns once the listener is subscribed to the channel."""
        self._bus.forward = self.forward
        for thread in self._threads:
            thread.start()
        if not self._listening.wait(timeout_s):
            log.warning("stream fan-out: not listening after %.0f s; retrying meanwhile", timeout_s)

    def forward(self, messages: list[Message]) -> None:
        """Queues this process's messages for the other processes (any thread)."""
        if messages and not self._stop.is_set():
            self._outbox.put(list(messages))

    def close(self) -> None:
        """Stops sending and listening."""
        self._bus.forward = None
        self._stop.set()
        self._outbox.put(None)
        for thread in self._threads:
            thread.join(timeout=5.0)

    def _send_forever(self) -> None:
        conn = None
        while (batch := self._next_batch()) is not None:
            try:
                conn = conn or psycopg.connect(self._dsn, autocommit=True)
                for payload in payloads(self.origin, batch):
                    conn.execute("SELECT pg_notify(%s, %s)", (self._channel, payload))
            except psycopg.Error as exc:
                log.warning("stream fan-out: %d messages not shared: %s", len(batch), exc)
                conn = _closed(conn)
        _closed(conn)

    def _next_batch(self) -> list[Message] | None:
        """Every message waiting (at least one), so that few round trips carry them; None once
        closing."""
        batch = self._outbox.get()
        if batch is None:
            return None
        while True:
            try:
                more = self._outbox.get_nowait()
            except queue.Empty:
                return batch
            if more is None:  # closing: send what came before, then stop
                self._outbox.put(None)
                return batch
            batch.extend(more)

    def _listen_forever(self) -> None:
        while not self._stop.is_set():
            try:
                with psycopg.connect(self._dsn, autocommit=True) as conn:
                    conn.execute(f'LISTEN "{self._channel}"')
                    self._listening.set()
                    while not self._stop.is_set():
                        for note in conn.notifies(timeout=0.5):
                            self._receive(note.payload)
            except psycopg.Error as exc:
                if self._stop.is_set():
                    break
                log.warning("stream fan-out: listener lost its connection: %s", exc)
                self._stop.wait(_RETRY_S)

    def _receive(self, payload: str) -> None:
        try:
            note = json.loads(payload)
            if note["o"] == self.origin:
                return
            messages = [(kind, data) for kind, data in note["m"]]
        except (ValueError, KeyError, TypeError):
            log.warning("stream fan-out: ignored a malformed notification")
            return
        self._bus.publish_local(messages)


def _closed(conn) -> None:
    if conn is not None:
        with contextlib.suppress(psycopg.Error):
            conn.close()
    return None
