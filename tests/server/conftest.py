"""Fixtures for the dispatch server: a fresh migrated database per test (SQLite, PostgreSQL),
the real app with a virtual clock, and an httpx client speaking to it over the ASGI transport."""

from __future__ import annotations

import asyncio
import os
import shutil
import uuid
from collections.abc import AsyncIterator, Iterator
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from pathlib import Path

import httpx
import psycopg
import pytest

from server.app import create_app, run_sweep
from server.migrate import upgrade
from server.services import maps, robots, staff
from server.settings import Settings
from sim.tunnel_map import shipped_map_path

PG_ADMIN = os.environ.get("HERMES_TEST_PG", "postgresql://postgres@127.0.0.1:5432/postgres")


class FakeClock:
    """A virtual clock: it moves only when a test advances it."""

    def __init__(self, start: datetime | None = None) -> None:
        self.now = start or datetime(2026, 1, 5, 9, 0, tzinfo=UTC)

    def __call__(self) -> datetime:
        return self.now

    def advance(self, seconds: float) -> None:
        """Moves time forward."""
        self.now += timedelta(seconds=seconds)


def pg_url(database: str) -> str:
    """The SQLAlchemy URL of one database on the test PostgreSQL server."""
    base = PG_ADMIN.rsplit("/", 1)[0].replace("postgresql://", "postgresql+psycopg://")
    return f"{base}/{database}"


def pg_admin(sql: str) -> None:
    """Runs one statement on the server's maintenance database, outside a transaction."""
    with psycopg.connect(PG_ADMIN, autocommit=True) as conn:
        conn.execute(sql)


@pytest.fixture(scope="session")
def sqlite_template(tmp_path_factory) -> Path:
    """A SQLite file migrated to head once; each test copies it."""
    path = tmp_path_factory.mktemp("template") / "hermes.db"
    upgrade(f"sqlite:///{path}")
    return path


@pytest.fixture(scope="session")
def pg_template() -> Iterator[str]:
    """A PostgreSQL database migrated to head once; each test clones it (CREATE ... TEMPLATE)."""
    name = f"hermes_tmpl_{uuid.uuid4().hex[:10]}"
    pg_admin(f'CREATE DATABASE "{name}"')
    try:
        upgrade(pg_url(name))
        yield name
    finally:
        pg_admin(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


@pytest.fixture(params=["sqlite", pytest.param("postgres", marks=pytest.mark.postgres)])
def db_url(request, tmp_path) -> Iterator[str]:
    """A fresh, migrated, empty database for one test, on each backend."""
    if request.param == "sqlite":
        path = tmp_path / "hermes.db"
        shutil.copyfile(request.getfixturevalue("sqlite_template"), path)
        yield f"sqlite:///{path}"
        return
    template = request.getfixturevalue("pg_template")
    name = f"hermes_test_{uuid.uuid4().hex[:10]}"
    pg_admin(f'CREATE DATABASE "{name}" TEMPLATE "{template}"')
    try:
        yield pg_url(name)
    finally:
        pg_admin(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


@pytest.fixture
def clock() -> FakeClock:
    return FakeClock()


@pytest.fixture
def settings(db_url) -> Settings:
    """Settings for a test: its database, no background sweep (tests run it: `Hermes.sweep`)."""
    return Settings(
        database_url=db_url, background_sweep=False, heartbeat_timeout_s=10.0, db_pool_size=5
    )


@dataclass
class RobotHandle:
    """A robot created for a test and the headers that authenticate it."""

    id: int
    token: str

    @property
    def headers(self) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.token}"}

    def path(self, call: str) -> str:
        return f"/api/v1/robots/{self.id}/{call}"


class Hermes:
    """The app under test, an HTTP client to it, and helpers to set up what a test needs."""

    def __init__(self, app, client: httpx.AsyncClient, clock: FakeClock, staff_key: str):
        self.app, self.client, self.clock = app, client, clock
        self.staff = {"Authorization": f"Bearer {staff_key}"}

    def db(self):
        """A session on the app's database, for setting up and for checking what was stored."""
        return self.app.state.session_factory()

    def add_robot(self, name: str, home: str | None = "B1") -> RobotHandle:
        """Creates a robot docked at `home`, through the service `hermes robots create` uses."""
        with self.db() as session:
            view = self.app.state.map_cache.view(session)
            robot, token = robots.create_robot(
                session=session, name=name, home=home, now=self.clock(), view=view
            )
            return RobotHandle(robot.id, token)

    async def submit(
        self, pickup="Building 2", destination="Building 4", priority="normal", **extra
    ) -> dict:
        """Submits a delivery and returns it (asserting the 201)."""
        body = {
            "sender": "Mail room",
            "recipient": "Dr. Ada",
            "pickup": pickup,
            "destination": destination,
            "priority": priority,
            **extra,
        }
        response = await self.client.post("/api/v1/deliveries", json=body, headers=self.staff)
        assert response.status_code == 201, response.text
        return response.json()

    async def robot_call(self, robot: RobotHandle, call: str, body: dict) -> dict:
        """One robot call that must succeed; returns its answer."""
        response = await self.client.post(robot.path(call), json=body, headers=robot.headers)
        assert response.status_code == 200, response.text
        return response.json()

    async def heartbeat(self, robot: RobotHandle, **state) -> dict:
        body = {"layer": "wall_following", "battery": 0.9, "docked": False, **state}
        return await self.robot_call(robot, "state", body)

    async def beacon(self, robot: RobotHandle, node: str) -> dict:
        return await self.robot_call(robot, "beacon", {"beacon": node, "rssi_dbm": -60.0})

    async def request_trip(self, robot: RobotHandle) -> dict:
        return await self.robot_call(robot, "request_trip", {})

    async def delivery(self, delivery_id: int) -> dict:
        response = await self.client.get(f"/api/v1/deliveries/{delivery_id}", headers=self.staff)
        assert response.status_code == 200, response.text
        return response.json()

    async def sweep(self) -> int:
        """One pass of the background sweep (offline robots, dwells), as its task runs it."""
        return await asyncio.to_thread(run_sweep, self.app)

    async def staff_post(self, path: str, body: dict | None = None) -> httpx.Response:
        return await self.client.post(path, json={} if body is None else body, headers=self.staff)


def load_test_maze(app, clock: FakeClock) -> None:
    """Imports the shipped test maze into the app's database."""
    import json

    data = json.loads(shipped_map_path("test-maze").read_text())
    with app.state.session_factory() as session:
        maps.import_map(session=session, data=data, now=clock(), source="test-maze.json")


@pytest.fixture
async def hermes(settings, clock) -> AsyncIterator[Hermes]:
    """The real app on a fresh database with the test maze and an admin API key."""
    app = create_app(settings, clock=clock)
    async with app.router.lifespan_context(app):
        load_test_maze(app, clock)
        with app.state.session_factory() as session:
            _key, secret = staff.create_api_key(
                session=session, name="tests", admin=True, now=clock()
            )
        transport = httpx.ASGITransport(app=app)
        # https, as a browser off loopback speaks to it: the session cookie is `Secure` there
        async with httpx.AsyncClient(transport=transport, base_url="https://hermes") as client:
            yield Hermes(app, client, clock, secret)
