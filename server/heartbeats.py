"""Group commit for heartbeats on PostgreSQL: a writer thread stores the pending state reports
(and idle robots' trip requests while nothing is queued) of many robots in a few statements
that each stand alone, in autocommit, on a connection of its own; each request is answered once
its report is stored. Beacons run on the event loop there (`server/beacons_pg.py`), and an
instruction never waits behind a batch. SQLite's writer runs on the event loop itself
(`server/heartbeats_sqlite.py`); the batch is the same (`server/heartbeat_batch.py`)."""

from __future__ import annotations

import asyncio
import queue
import threading
from datetime import datetime
from typing import Any

from server import heartbeat_batch as batches
from server.heartbeat_batch import Pending


class HeartbeatWriter(batches.LeanWriter):
    """Stores heartbeats on the lean path in batches, on one thread that lives with the app
    (state reports and idle polls: PostgreSQL's beacons go to `AsyncBeacons`)."""

    def __init__(
        self,
        app: Any,
        loop: asyncio.AbstractEventLoop,
        name: str = "hermes-heartbeats",
    ) -> None:
        self._app, self._loop = app, loop
        # its own connection (no pool checkout and ping per batch), in autocommit: each
        # statement is its own transaction, with no BEGIN and COMMIT round trips (the lean
        # statements on PostgreSQL are written to stand alone)
        self._connection = batches.OwnConnection(
            app, lambda: app.state.engine.connect().execution_options(isolation_level="AUTOCOMMIT")
        )
        self._queue: queue.SimpleQueue[Pending | None] = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    async def _submit(
        self, kind: str, robot_id: int, token: str, report: Any, now: datetime
    ) -> Any:
        future = self._loop.create_future()
        self._queue.put(Pending(kind, robot_id, token, report, now, future))
        return await future

    async def close(self) -> None:
        """Finishes the queued reports and stops the thread (waiting 10 s at most)."""
        self._queue.put(None)
        await asyncio.to_thread(self._thread.join, 10)

    def _run(self) -> None:
        while (batch := self._take()) is not None:
            self._write(batch)
        self._connection.drop()

    def _take(self) -> list[Pending] | None:
        first = self._queue.get()
        if first is None:
            return None
        batch = [first]
        while len(batch) < batches.MAX_BATCH:
            try:
                item = self._queue.get_nowait()
            except queue.Empty:
                break
            if item is None:
                self._queue.put(None)
                break
            batch.append(item)
        return batch

    def _write(self, batch: list[Pending]) -> None:
        """The batch, each statement standing alone; each request gets its own outcome."""
        outcomes: dict[int, Any] = {}
        try:
            with self._connection.session() as session:
                batches.write_batch(self._app, session, batch, outcomes)
                session.commit()
        except Exception as exc:  # the database failed: the requests not yet stored hear it
            # (in autocommit, what a statement stored stands)
            outcomes = {id(item): outcomes.get(id(item), exc) for item in batch}
            self._connection.drop()  # the next batch starts on a fresh one
        settled = [(item.future, outcomes[id(item)]) for item in batch]
        self._loop.call_soon_threadsafe(batches.settle_all, settled)  # one wake-up of the loop
