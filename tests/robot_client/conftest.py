"""The real dispatch server in-process (over httpx's ASGI transport, on the simulation's clock),
the simulator and real robot clients with the Hermes agent: fleets that deliver end to end."""

from __future__ import annotations

import asyncio
import json
import shutil
from collections.abc import AsyncIterator
from datetime import UTC, datetime, timedelta
from pathlib import Path

import httpx
import pytest

from robot_client.config import load_config
from robot_client.fleet import Fleet, build_robots, place_at_docks
from robot_client.registry import register
from server.app import create_app, run_sweep
from server.migrate import upgrade
from server.services import maps, staff
from server.settings import Settings
from sim.simulator import SimConfig, Simulator
from sim.tunnel_map import load_map, shipped_map_path
from sim.world import build_world

START = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)
SIM = SimConfig()  # 50 Hz steps: a bump must be seen (a coarser step stops a robot short of it)


class Switch(httpx.AsyncBaseTransport):
    """The transport to the in-process app; while the server is down, connections fail."""

    def __init__(self) -> None:
        self.inner: httpx.ASGITransport | None = None

    async def handle_async_request(self, request: httpx.Request) -> httpx.Response:
        if self.inner is None:
            raise httpx.ConnectError("connection refused: the server is down", request=request)
        return await self.inner.handle_async_request(request)


class Hermes:
    """One run: the server (startable, stoppable), the world, the fleet, and staff calls."""

    def __init__(self, db_url: str, map_data: dict, sim: Simulator, settings: Settings) -> None:
        self.db_url, self.map_data, self.sim, self.settings = db_url, map_data, sim, settings
        self.switch = Switch()
        self.client = httpx.AsyncClient(transport=self.switch, base_url="http://hermes")
        self.app = self._context = None
        self.key = ""
        self.fleet: Fleet | None = None

    def clock(self) -> datetime:
        """The server's time: the simulation's."""
        return START + timedelta(seconds=self.sim.now_s)

    async def start(self) -> None:
        """Starts the server (again) on the same database."""
        self.app = create_app(self.settings, clock=self.clock)
        self._context = self.app.router.lifespan_context(self.app)
        await self._context.__aenter__()
        self.switch.inner = httpx.ASGITransport(app=self.app)

    async def stop(self) -> None:
        """Stops the server: robot calls fail until it starts again."""
        self.switch.inner = None
        await self._context.__aexit__(None, None, None)

    def seed_database(self) -> None:
        """Imports the map and creates the admin key, as an operator would."""
        with self.app.state.session_factory() as session:
            maps.import_map(session=session, data=self.map_data, now=self.clock(), source="test")
            _key, self.key = staff.create_api_key(session=session, name="fleet", admin=True,
                                                  now=self.clock())

    @property
    def staff(self) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.key}"}

    async def add_fleet(self, homes: list[str], seed: int = 1) -> Fleet:
        """Registers robots over HTTP, places them docked at their homes, builds their clients."""
        names = [f"robot-{i + 1}" for i in range(len(homes))]
        registered = await register(self.client, self.key, names, homes)
        place_at_docks(self.sim, homes)
        robots = build_robots(self.sim, self.client, registered, load_config(), seed)
        self.fleet = Fleet(self.sim, robots)
        await self.fleet.announce()
        return self.fleet

    async def submit(self, pickup: str, destination: str) -> int:
        body = {"sender": "Mail room", "recipient": "Dr. Ada", "pickup": pickup,
                "destination": destination}
        response = await self.client.post("/api/v1/deliveries", json=body, headers=self.staff)
        assert response.status_code == 201, response.text
        return response.json()["id"]

    async def deliveries(self) -> list[dict]:
        response = await self.client.get("/api/v1/deliveries", headers=self.staff)
        assert response.status_code == 200, response.text
        return response.json()

    async def all_delivered(self) -> bool:
        """True once every delivery is delivered; first runs the server's sweep (offline robots,
        dwells over) at the simulation's time, as its background sweep would."""
        if self.switch.inner is None:
            return False
        await asyncio.to_thread(run_sweep, self.app)
        return all(d["status"] == "delivered" for d in await self.deliveries())


def building_dock(map_data: dict, building: str) -> str:
    """The dock node of a building."""
    return next(n["name"] for n in map_data["nodes"]
                if n["kind"] == "destination" and n.get("building") == building)


@pytest.fixture(scope="session")
def migrated(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("template") / "hermes.db"
    upgrade(f"sqlite:///{path}")
    return path


def _loaded(data: dict, tmp_path: Path):
    path = tmp_path / "map.json"
    path.write_text(json.dumps(data))
    return load_map(path)


@pytest.fixture
async def hermes_run(migrated, tmp_path) -> AsyncIterator:
    """Builds a run on a fresh SQLite copy for a map (a shipped name, or map data); each
    fleet is settled and each server stopped at the end of the test."""
    made: list[Hermes] = []

    async def make(map_name: str = "test-maze", map_data: dict | None = None, seed: int = 1,
                   **settings) -> Hermes:
        data = map_data or json.loads(shipped_map_path(map_name).read_text())
        path = tmp_path / f"hermes-{len(made)}.db"
        shutil.copyfile(migrated, path)
        config = Settings(database_url=f"sqlite:///{path}", background_sweep=False,
                          load_dwell_s=5.0, receipt_dwell_s=5.0, **settings)
        sim = Simulator(build_world(_loaded(data, tmp_path)), [], seed=seed, config=SIM)
        made.append(Hermes(f"sqlite:///{path}", data, sim, config))
        await made[-1].start()
        made[-1].seed_database()
        return made[-1]

    yield make
    for hermes in made:
        if hermes.fleet is not None:
            await hermes.fleet.close()
        if hermes.switch.inner is not None:
            await hermes.stop()
        await hermes.client.aclose()
