"""Fixtures for the pages: the real app on a fresh SQLite file with the test maze and staff,
an httpx client speaking to it (signed in through the sign-in form), and a live server."""

from __future__ import annotations

import json
import os
import re
import shutil
import threading
import time
from collections.abc import AsyncIterator, Iterator
from dataclasses import dataclass
from datetime import UTC, datetime, timedelta
from pathlib import Path

import httpx
import pytest

from server.app import create_app
from server.db import make_engine, make_session_factory
from server.migrate import upgrade
from server.services import maps, robots, staff
from server.settings import Settings
from sim.tunnel_map import shipped_map_path

PASSWORD = "correct horse battery"
CSRF = re.compile(r'name="csrf_token" value="([0-9a-f]+)"')


class Clock:
    """A virtual clock: it moves only when a test advances it."""

    def __init__(self) -> None:
        self.now = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)

    def __call__(self) -> datetime:
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += timedelta(seconds=seconds)


@dataclass
class Robot:
    """A robot made for a test and its token."""

    id: int
    token: str

    @property
    def headers(self) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.token}"}


def prepare(session, now: datetime) -> str:
    """Imports the test maze, creates the staff (ada, admin; bob) and an API key; the key."""
    data = json.loads(shipped_map_path("test-maze").read_text())
    maps.import_map(session=session, data=data, now=now, source="test-maze.json")
    staff.create_user(session=session, name="ada", password=PASSWORD, admin=True, now=now)
    staff.create_user(session=session, name="bob", password=PASSWORD, admin=False, now=now)
    return staff.create_api_key(session=session, name="tests", admin=True, now=now)[1]


def add_robot(app, name: str, home: str, now: datetime) -> Robot:
    """A robot docked at `home`, made by the service `hermes robots create` uses."""
    with app.state.session_factory() as session:
        view = app.state.map_cache.view(session)
        robot, token = robots.create_robot(session=session, name=name, home=home, now=now,
                                           view=view)
        return Robot(robot.id, token)


class Pages:
    """The app under test, a browser-like client of its pages, and the API beside them."""

    def __init__(self, app, client: httpx.AsyncClient, clock: Clock, key: str) -> None:
        self.app, self.client, self.clock = app, client, clock
        self.api = {"Authorization": f"Bearer {key}"}

    async def token(self, path: str = "/signin") -> str:
        """The CSRF token of the forms on a page."""
        page = await self.client.get(path)
        return CSRF.search(page.text).group(1)

    async def sign_in(self, name: str = "ada", password: str = PASSWORD) -> httpx.Response:
        token = await self.token()
        form = {"csrf_token": token, "name": name, "password": password, "next": "/deliveries"}
        return await self.client.post("/signin", data=form)

    async def post_form(self, path: str, form: dict, page: str | None = None) -> httpx.Response:
        """Posts a form with the CSRF token of `page` (the form's own page by default)."""
        token = await self.token(page or path)
        return await self.client.post(path, data={"csrf_token": token, **form})

    async def deliveries(self) -> list[dict]:
        answer = await self.client.get("/api/v1/deliveries", headers=self.api)
        assert answer.status_code == 200, answer.text
        return answer.json()

    def robot(self, name: str = "r1", home: str = "B1") -> Robot:
        return add_robot(self.app, name, home, self.clock())

    async def robot_call(self, robot: Robot, call: str, body: dict) -> dict:
        path = f"/api/v1/robots/{robot.id}/{call}"
        answer = await self.client.post(path, json=body, headers=robot.headers)
        assert answer.status_code == 200, answer.text
        return answer.json()


@pytest.fixture(scope="session")
def template(tmp_path_factory) -> tuple[Path, str]:
    """A SQLite file migrated and prepared once (the map, the staff, the key); and the key."""
    path = tmp_path_factory.mktemp("web-template") / "hermes.db"
    return path, _prepared(f"sqlite:///{path}")


@pytest.fixture
def database(template, tmp_path) -> tuple[str, str]:
    """A fresh copy of the prepared SQLite file for one test: its URL and its API key."""
    path = tmp_path / "hermes.db"
    shutil.copyfile(template[0], path)
    return f"sqlite:///{path}", template[1]


@pytest.fixture
def pg_database() -> Iterator[tuple[str, str]]:
    """A fresh PostgreSQL database on the test server, migrated and prepared: URL and key."""
    import uuid

    import psycopg

    admin = os.environ.get("HERMES_TEST_PG", "postgresql://postgres@127.0.0.1:5432/postgres")
    name = f"hermes_web_{uuid.uuid4().hex[:10]}"
    with psycopg.connect(admin, autocommit=True) as connection:
        connection.execute(f'CREATE DATABASE "{name}"')
    url = admin.rsplit("/", 1)[0].replace("postgresql://", "postgresql+psycopg://") + "/" + name
    try:
        yield url, _prepared(url)
    finally:
        with psycopg.connect(admin, autocommit=True) as connection:
            connection.execute(f'DROP DATABASE IF EXISTS "{name}" WITH (FORCE)')


def _prepared(url: str) -> str:
    """Migrates the database and prepares it (the map, the staff, the key); the key."""
    upgrade(url)
    engine = make_engine(url, pool_size=1)
    try:
        with make_session_factory(engine)() as session:
            return prepare(session, Clock()())
    finally:
        engine.dispose()


@pytest.fixture
async def pages(database) -> AsyncIterator[Pages]:
    """The real app with the test maze and its staff, and a client with a cookie jar."""
    async for client in _pages(database):
        yield client


@pytest.fixture
async def pg_pages(pg_database) -> AsyncIterator[Pages]:
    """The same on PostgreSQL."""
    async for client in _pages(pg_database):
        yield client


async def _pages(database: tuple[str, str]) -> AsyncIterator[Pages]:
    (url, key), clock = database, Clock()
    settings = Settings(database_url=url, background_sweep=False, db_pool_size=5)
    app = create_app(settings, clock=clock)
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="https://hermes") as client:
            yield Pages(app, client, clock, key)


@dataclass
class LiveServer:
    """A real uvicorn server of the app on a free port."""

    app: object
    url: str
    key: str
    password: str = PASSWORD  # ada's (admin) and bob's

    def robot(self, name: str, home: str) -> Robot:
        return add_robot(self.app, name, home, datetime.now(UTC))


@pytest.fixture
def live_server(database) -> Iterator[LiveServer]:
    """`hermes serve` as a test runs it: uvicorn on 127.0.0.1, on a port the system picks."""
    import uvicorn

    url, key = database
    app = create_app(Settings(database_url=url, db_pool_size=5))
    config = uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning",
                            timeout_graceful_shutdown=2)
    server = uvicorn.Server(config)
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    deadline = time.monotonic() + 20
    while not server.started:
        assert time.monotonic() < deadline and thread.is_alive(), "the server did not start"
        time.sleep(0.02)
    port = server.servers[0].sockets[0].getsockname()[1]
    try:
        yield LiveServer(app, f"http://127.0.0.1:{port}", key)
    finally:
        server.should_exit = True
        thread.join(timeout=10)
