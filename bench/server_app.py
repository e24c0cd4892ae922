"""The server side of bench_server.py: a fresh database per run, its robots, and the real app
under uvicorn (plus a bare endpoint to compare with, and the time each request spent in the app,
sent back in an `x-app-ms` header so the load process can tell server time from its own)."""

import contextlib
import json
import os
import tempfile
import time
import uuid
from collections.abc import Iterator
from typing import Any

PG_ADMIN = os.environ.get("HERMES_BENCH_PG", "postgresql://postgres@127.0.0.1:5432/postgres")
MAP_NAME = "carleton"


class AppTiming:
    """ASGI middleware: adds `x-app-ms`, the milliseconds from the request reaching the app to
    its answer starting (queueing for the database included; HTTP parsing and sockets not)."""

    def __init__(self, app: Any) -> None:
        self.app = app

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        started = time.perf_counter()

        async def timed_send(message: dict) -> None:
            if message["type"] == "http.response.start":
                elapsed = f"{(time.perf_counter() - started) * 1000:.3f}".encode()
                message["headers"] = [*message.get("headers", []), (b"x-app-ms", elapsed)]
            await send(message)

        await self.app(scope, receive, timed_send)


def serve(url: str, port: int, http: str = "httptools") -> None:
    """Runs the real app (plus a bare endpoint for comparison) under uvicorn, with the protocol
    `hermes serve` runs (`httptools` or `h11`, the head bounded) or uvicorn's own (`uvicorn`)."""
    import faulthandler
    import signal

    faulthandler.register(signal.SIGUSR1, all_threads=True)  # `kill -USR1 <pid>`: stacks
    import uvicorn

    from server.app import create_app, request_limits
    from server.protocol import Ok, StateReport
    from server.runtime.http_protocol import uvicorn_options
    from server.settings import Settings

    settings = Settings(
        database_url=url,
        load_dwell_s=2.0,
        receipt_dwell_s=2.0,
        heartbeat_timeout_s=30.0,
        db_pool_size=20,
    )
    app = create_app(settings)

    @app.post("/bench/bare/{robot_id}", response_model=Ok)
    async def bare(robot_id: int, report: StateReport) -> Ok:
        """The same body parsed and validated, no auth and no database."""
        return Ok()

    app.add_middleware(AppTiming)
    limits = request_limits(settings)
    options = {"http": "auto"} if http == "uvicorn" else uvicorn_options(limits, http)
    uvicorn.run(app, host="127.0.0.1", port=port, log_level="warning", access_log=False, **options)


@contextlib.contextmanager
def database(backend: str) -> Iterator[str]:
    """A fresh database URL for one run, removed afterwards."""
    if backend == "sqlite":
        with tempfile.TemporaryDirectory() as tmp:
            yield f"sqlite:///{tmp}/bench.db"
        return
    import psycopg

    name = f"hermes_bench_{uuid.uuid4().hex[:8]}"
    with psycopg.connect(PG_ADMIN, autocommit=True) as conn:
        conn.execute(f'CREATE DATABASE "{name}"')
    try:
        base = PG_ADMIN.rsplit("/", 1)[0].replace("postgresql://", "postgresql+psycopg://")
        yield f"{base}/{name}"
    finally:
        with psycopg.connect(PG_ADMIN, autocommit=True) as conn:
            conn.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


def populate(url: str, robots: int) -> dict:
    """Migrates, imports the campus map, creates an API key and the robots (at docks)."""
    from datetime import UTC, datetime

    from server.db import make_engine, make_session_factory
    from server.migrate import upgrade
    from server.services import maps, staff
    from sim.tunnel_map import shipped_map_path

    upgrade(url)
    engine = make_engine(url, pool_size=1)
    now = datetime.now(UTC)
    data = json.loads(shipped_map_path(MAP_NAME).read_text())
    with make_session_factory(engine)() as session:
        row = maps.import_map(session=session, data=data, now=now)
        docks = sorted(maps.buildings(session, row.id).items())
        _key, key = staff.create_api_key(session=session, name="bench", admin=True, now=now)
        fleet = [
            _robot(session, f"bench-{i}", docks[i % len(docks)][1], now) for i in range(robots)
        ]
    engine.dispose()
    return {"key": key, "robots": fleet, "buildings": [b for b, _ in docks]}


def _robot(session: Any, name: str, home: str, now: Any) -> dict:
    from server.services import robots as robot_service

    robot, token = robot_service.create_robot(session=session, name=name, home=home, now=now)
    return {"id": robot.id, "token": token, "home": home}
