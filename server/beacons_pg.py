"""PostgreSQL's beacons on the event loop: the lean beacon (`lean_beacon`) run over async
psycopg, so that a robot waiting for its instruction crosses no thread.

On the threaded writers a beacon was handed to a writer thread and its answer handed back to
the event loop; each hand-off waited for the interpreter's lock, behind whatever the other
thread was running (up to a 5 ms switch interval each). Here the event loop sends the statement
itself and awaits its answer like any other socket. The code that decides and writes is the
same function the writers run: SQLAlchemy's `run_sync` runs it in a greenlet whose database
calls await the async driver.

A few connections of its own, in autocommit (the lean statements stand alone; see
`lean_beacon_pg`), each running one beacon at a time. SQLite's beacons go to its writer on the
event loop (`server/heartbeats_sqlite.py`): its driver has no async interface, and its calls
are local and short."""

from __future__ import annotations

import asyncio
import contextlib
from datetime import datetime
from typing import Any

from sqlalchemy.engine import URL, Connection, make_url
from sqlalchemy.ext.asyncio import AsyncConnection, AsyncEngine, create_async_engine
from sqlalchemy.orm import Session

from server.protocol import BeaconAnswer, BeaconReport
from server.schemas import robot_row_message
from server.services.errors import DomainError
from server.services.lean_beacon import lean_beacon

CONNECTIONS = 3  # beacons at once; at 500 robots some 20 a second arrive, each ~1 ms long
APPLICATION_NAME = "hermes-beacons"
CLOSE_TIMEOUT_S = 10.0  # as long as the writer thread's join at shutdown
VIEW_STALE_S = 5.0  # the map's revision check is left to the heartbeats (see MapCache.view)


def async_url(url: str) -> URL:
    """The database URL with psycopg as its driver (which has an async interface)."""
    return make_url(url).set(drivername="postgresql+psycopg")


class AsyncBeacons:
    """Beacons on the lean path, over async psycopg on the event loop (PostgreSQL only)."""

    def __init__(self, app: Any, connections: int = CONNECTIONS) -> None:
        self._app = app
        url = async_url(app.state.settings.database_url)
        # its own connections, kept open: no pool checkout, no ping, no reset per beacon
        self.engine: AsyncEngine = create_async_engine(
            url,
            pool_size=connections,
            max_overflow=0,
            isolation_level="AUTOCOMMIT",
            connect_args={"application_name": APPLICATION_NAME},  # in pg_stat_activity
        )
        # last in, first out: the connection just used goes again, and the others (None until
        # first needed) are opened only when beacons overlap
        self._idle: asyncio.LifoQueue[AsyncConnection | None] = asyncio.LifoQueue()
        self._connections = connections
        for _ in range(connections):
            self._idle.put_nowait(None)
        self._closed = False
        # what each robot's last lean beacon left (a beacon then needs no read)
        self._known: dict[int, dict] = {}

    async def beacon(
        self, robot_id: int, token: str, report: BeaconReport, now: datetime
    ) -> BeaconAnswer | None:
        """The instruction once stored, None for the full path; a DomainError of the report
        (an unknown beacon) or the database's error is raised."""
        connection, kept = await self._idle.get(), None
        try:
            connection = connection or await self.engine.connect()
            found = await connection.run_sync(self._lean, robot_id, token, report, now)
            kept = connection
        except DomainError:  # the report's fault (an unknown beacon): the connection is fine
            kept = connection
            raise
        except BaseException:
            # broken, or stopped mid-statement: the next beacon opens a new one (the robot lane
            # sends this one to the routes, whose beacon tries again)
            await _discard(connection, broken=True)
            raise
        finally:
            self._idle.put_nowait(kept)
        if found is None:
            return None
        answer, robot = found
        if self._app.state.bus.has_audience:
            self._app.state.bus.publish([("robot", robot_row_message(robot))])
        return answer

    def _lean(
        self, connection: Connection, robot_id: int, token: str, report: BeaconReport, now: datetime
    ) -> tuple[BeaconAnswer, dict[str, Any]] | None:
        """The writers' lean beacon, on this (greenlet-bridged) connection."""
        with Session(bind=connection) as session:
            view = self._app.state.map_cache.view(session, VIEW_STALE_S)
        return lean_beacon(
            connection=connection,
            robot_id=robot_id,
            token=token,
            report=report,
            view=view,
            now=now,
            known=self._known,
        )

    async def close(self, timeout_s: float = CLOSE_TIMEOUT_S) -> None:
        """Closes the connections: a beacon still running may finish first, for `timeout_s`
        at most (a database that stopped answering must not hold the server's shutdown)."""
        if self._closed:
            return
        self._closed = True
        with contextlib.suppress(TimeoutError):
            async with asyncio.timeout(timeout_s):
                for _ in range(self._connections):
                    await _discard(await self._idle.get())
        await self.engine.dispose()


async def _discard(connection: AsyncConnection | None, *, broken: bool = False) -> None:
    """Closes a connection; a broken one is also dropped from the engine's pool (closed at
    the database too), so that no later beacon gets it back."""
    if connection is not None:
        with contextlib.suppress(Exception):
            if broken:
                await connection.invalidate()
            await connection.close()
