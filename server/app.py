"""The dispatch server's application factory."""

from __future__ import annotations

import asyncio
import contextlib
import gc
import logging
import sys
from collections.abc import AsyncIterator, Callable, Iterator
from contextlib import asynccontextmanager
from datetime import UTC, datetime

from fastapi import FastAPI
from fastapi_offline import FastAPIOffline
from sqlalchemy import event
from starlette.concurrency import run_in_threadpool

from server import errors, openapi
from server.db import make_engine, make_session_factory
from server.routes import deliveries, maps, robots, session, stream
from server.runtime.limits import Limits, RequestLimits
from server.runtime.robot_writer import RobotWriter
from server.runtime.sign_in_guard import SignInGuard
from server.runtime.stream import EventBus
from server.services import fleet
from server.services.errors import NotFound
from server.services.events import take_outbox
from server.services.maps import MapCache
from server.settings import Settings, get_settings

log = logging.getLogger("hermes.server")
Clock = Callable[[], datetime]
GC_THRESHOLDS = (10_000, 50, 100)  # the cyclic collector's, while the server runs
SWITCH_INTERVAL_S = 0.0005  # how long a thread keeps the interpreter while another waits


def utc_now() -> datetime:
    """The wall clock, in UTC."""
    return datetime.now(UTC)


def in_utc(clock: Clock) -> Clock:
    """The clock's readings as UTC instants, whatever zone it keeps (answers give UTC)."""
    return lambda: clock().astimezone(UTC)


def create_app(settings: Settings | None = None, *, clock: Clock | None = None) -> FastAPI:
    """Builds the app; the database is opened by the lifespan, not here."""
    app = FastAPIOffline(  # /docs and /redoc from the package's own assets, not a CDN
        title="Hermes dispatch server",
        version="1.0",
        lifespan=lifespan,
        description="Campus mail robots: deliveries, trips, navigation, live stream.",
    )
    app.state.settings = settings or get_settings()
    app.state.clock = in_utc(clock) if clock else utc_now
    app.state.sign_in_guard = SignInGuard(app.state.clock)
    errors.install(app)
    openapi.install(app)
    app.add_middleware(RequestLimits, limits=request_limits(app.state.settings))
    for module in (robots, deliveries, maps, session, stream):
        app.include_router(module.router, prefix="/api/v1")
    from web.pages import install as install_pages  # the staff pages and live map (web/)

    install_pages(app)
    return app


def request_limits(settings: Settings) -> Limits:
    """The bounds every request is held to, from the settings."""
    return Limits(
        body_bytes=settings.max_body_bytes,
        header_bytes=settings.max_header_bytes,
        url_bytes=settings.max_url_bytes,
        read_timeout_s=settings.read_timeout_s,
    )


@asynccontextmanager
async def lifespan(app: FastAPI) -> AsyncIterator[None]:
    """Opens the engine, session factory, event bus and robots' writer; runs the sweep; closes
    them at the end."""
    settings: Settings = app.state.settings
    engine = make_engine(
        settings.database_url,
        pool_size=settings.db_pool_size,
        busy_timeout_ms=settings.sqlite_busy_timeout_ms,
    )
    app.state.engine, app.state.bus = engine, EventBus()
    app.state.session_factory = _session_factory(engine, app.state.bus)
    app.state.map_cache = MapCache()
    app.state.bus.bind(asyncio.get_running_loop())
    postgres = engine.dialect.name == "postgresql"
    fanout = await asyncio.to_thread(_start_fanout, settings, app.state.bus, postgres=postgres)
    app.state.robot_writer = RobotWriter(app, max_waiting=settings.robot_calls_waiting)
    task = asyncio.create_task(_sweep_forever(app)) if settings.background_sweep else None
    with _interpreter_tuned_for_serving():
        try:
            yield
        finally:
            await _shut_down(app, task, fanout)


async def _shut_down(app: FastAPI, sweep: asyncio.Task | None, fanout) -> None:
    """Stops the sweep, the writers and the fan-out; ends the streams; closes the database."""
    if sweep is not None:
        sweep.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await sweep
    await app.state.robot_writer.close()
    if fanout is not None:
        fanout.close()
    app.state.bus.close()
    app.state.engine.dispose()


@contextlib.contextmanager
def _interpreter_tuned_for_serving() -> Iterator[None]:
    """What exists by now (modules, the app, its caches) lives as long as the server: frozen out
    of the cyclic collector's sight, a full collection no longer walks it; and the younger
    generations are collected less often (under load, collections paused every request for
    15-200 ms several times a second; almost everything a request makes is freed by its
    reference count anyway). The robots' writer thread gets the interpreter back within 0.5 ms
    of each database round trip, not the default 5 ms the event loop may keep it (at 500
    robots on PostgreSQL, state p50 540-630 ms before, 26-30 ms after). Restored when serving
    ends."""
    thresholds, interval = gc.get_threshold(), sys.getswitchinterval()
    gc.freeze()
    gc.set_threshold(*GC_THRESHOLDS)
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    try:
        yield
    finally:
        sys.setswitchinterval(interval)
        gc.set_threshold(*thresholds)
        gc.unfreeze()


def _start_fanout(settings: Settings, bus: EventBus, *, postgres: bool):
    """Shares the stream with the other server processes, when asked to (PostgreSQL only)."""
    if not settings.stream_fanout:
        return None
    if not postgres:
        log.warning("stream fan-out needs PostgreSQL; this server's stream stays its own")
        return None
    from server.runtime.fanout import StreamFanout

    fanout = StreamFanout(settings.database_url, bus)
    fanout.start()
    return fanout


def _session_factory(engine, bus: EventBus):
    """Sessions whose committed changes go out on the bus, and whose rolled-back ones do not."""
    factory = make_session_factory(engine)
    event.listen(factory, "after_commit", lambda s: bus.publish(take_outbox(s)))
    event.listen(factory, "after_rollback", take_outbox)
    return factory


def run_sweep(app: FastAPI) -> int:
    """One pass of the offline and dwell checks, at the app's clock time."""
    with app.state.session_factory() as db:
        try:
            view = app.state.map_cache.view(db)
        except NotFound:
            view = None
        return fleet.sweep(
            session=db, now=app.state.clock(), settings=app.state.settings, view=view
        )


async def _sweep_forever(app: FastAPI) -> None:
    """Runs the sweep every `sweep_interval_s` of wall time."""
    while True:
        await asyncio.sleep(app.state.settings.sweep_interval_s)
        try:
            await run_in_threadpool(run_sweep, app)
        except Exception:  # keep sweeping; the next pass retries
            log.exception("sweep failed")
