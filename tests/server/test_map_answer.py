"""`GET /api/v1/map` answers the map file's own nodes and tunnels: every field, as the file
gives it (or as the format derives it when the file leaves it out)."""

from __future__ import annotations

import copy
from collections.abc import AsyncIterator

import httpx
import pytest

from server.app import create_app
from server.services import maps, staff
from tests.server.map_files import (
    file_nodes,
    file_tunnels,
    served_nodes,
    served_tunnels,
    shipped,
)


class MapServer:
    """The real app on an empty database: a test imports the map it serves."""

    def __init__(self, app, client: httpx.AsyncClient, clock, key: str) -> None:
        self.app, self.client, self.clock = app, client, clock
        self.headers = {"Authorization": f"Bearer {key}"}

    def load(self, data: dict) -> None:
        """Imports a map file's contents as the map in use."""
        with self.app.state.session_factory() as session:
            maps.import_map(session=session, data=data, now=self.clock(), source="test")

    async def served(self) -> dict:
        response = await self.client.get("/api/v1/map", headers=self.headers)
        assert response.status_code == 200, response.text
        return response.json()


@pytest.fixture
async def server(settings, clock) -> AsyncIterator[MapServer]:
    app = create_app(settings, clock=clock)
    async with app.router.lifespan_context(app):
        with app.state.session_factory() as session:
            _row, key = staff.create_api_key(session=session, name="t", admin=False, now=clock())
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://hermes") as client:
            yield MapServer(app, client, clock, key)


def with_changes(data: dict) -> dict:
    """The map with its last tunnel closed and its first one wider, as the format allows."""
    changed = copy.deepcopy(data)
    changed["tunnels"][-1]["open"] = False
    changed["tunnels"][0]["width_m"] = data["tunnel_width_m"] + 1.5
    return changed


@pytest.mark.parametrize("name", ["test-maze", "carleton"])
async def test_the_map_answer_is_the_files_nodes_and_tunnels(server, name):
    data = with_changes(shipped(name))
    server.load(data)
    answer = await server.served()
    assert answer["name"] == data["name"] and answer["tunnel_width_m"] == data["tunnel_width_m"]
    assert len(answer["nodes"]) == len(data["nodes"])
    assert served_nodes(answer) == file_nodes(data)
    assert len(answer["tunnels"]) == len(data["tunnels"])
    assert served_tunnels(answer) == file_tunnels(data)
    docks = {n["building"]: n["name"] for n in data["nodes"] if n["kind"] == "destination"}
    assert answer["buildings"] == docks


async def test_positions_a_file_leaves_out_follow_from_its_sides_and_lengths(server):
    data = {
        "name": "walk",
        "tunnel_width_m": 2.5,
        "nodes": [
            {"name": "X", "kind": "intersection"},
            {"name": "D1", "kind": "destination", "building": "North Hall"},
            {"name": "D2", "kind": "destination", "building": "West Hall"},
        ],
        "tunnels": [
            {"a": "X", "side_a": "north", "b": "D1", "side_b": "south", "length_m": 12.0},
            {"a": "X", "side_a": "west", "b": "D2", "side_b": "east", "length_m": 7.5},
        ],
    }
    server.load(data)
    nodes = served_nodes(await server.served())
    assert nodes == {
        "X": ("intersection", None, 0.0, 0.0),  # the walk starts at the first node
        "D1": ("destination", "North Hall", 0.0, 12.0),
        "D2": ("destination", "West Hall", -7.5, 0.0),
    }
