"""The live stream over real HTTP (uvicorn): a robot's report in, the event out; a clean stop."""

from __future__ import annotations

import asyncio
import json
import signal
import threading

import httpx
import pytest
import uvicorn
from sse_starlette.sse import AppStatus

from server.app import create_app
from server.services import robots, staff
from tests.server.conftest import load_test_maze
from tests.server.test_bad_input import assert_error


class LiveServer:
    """The app served by uvicorn in a thread, on a port it picks itself (port 0: no race for
    a port found free and then taken)."""

    def __init__(self, app) -> None:
        config = uvicorn.Config(app, host="127.0.0.1", port=0, log_level="warning")
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(target=self.server.run, daemon=True)

    async def start(self) -> None:
        self.thread.start()
        async with asyncio.timeout(15):
            while not self.server.started:
                await asyncio.sleep(0.02)
        port = self.server.servers[0].sockets[0].getsockname()[1]
        self.url = f"http://127.0.0.1:{port}"

    def stop(self) -> None:
        """Stops it the way Ctrl-C does (uvicorn's signal handler)."""
        self.server.handle_exit(signal.SIGINT, None)


@pytest.fixture
async def live(settings, clock):
    app = create_app(settings, clock=clock)
    server = LiveServer(app)
    await server.start()
    load_test_maze(app, clock)
    with app.state.session_factory() as session:
        _row, key = staff.create_api_key(session=session, name="k", admin=True, now=clock())
        robot, token = robots.create_robot(session=session, name="r1", home="B1", now=clock())
    server.staff = {"Authorization": f"Bearer {key}"}
    server.robot = (robot.id, {"Authorization": f"Bearer {token}"})
    server.app = app
    try:
        yield server
    finally:
        server.stop()
        server.thread.join(15)
        AppStatus.should_exit = False  # sse-starlette's flag is process-wide


async def events(response):
    """Parses the SSE stream into (event, data) pairs."""
    kind = None
    async for line in response.aiter_lines():
        if line.startswith("event:"):
            kind = line.split(":", 1)[1].strip()
        elif line.startswith("data:") and kind:
            yield kind, json.loads(line.split(":", 1)[1])
            kind = None


async def test_a_robot_report_comes_out_on_the_stream(live):
    robot_id, robot_headers = live.robot
    async with (
        httpx.AsyncClient(base_url=live.url, timeout=10) as client,
        asyncio.timeout(20),
        client.stream("GET", "/api/v1/stream", headers=live.staff) as response,
    ):
        assert response.status_code == 200
        stream = events(response)
        assert (await anext(stream))[0] == "hello"
        body = {
            "layer": "wall_following",
            "battery": 0.7,
            "docked": False,
            "last_beacon": "I1",
            "pose": {"x": 1.0, "y": 0.5, "yaw": 3.1},
        }
        answer = await client.post(
            f"/api/v1/robots/{robot_id}/state", json=body, headers=robot_headers
        )
        assert answer.json() == {"ok": True}
        kind, data = await anext(stream)
    assert kind == "robot"
    assert data["id"] == robot_id and data["last_beacon"] == "I1" and data["battery"] == 0.7
    assert data["pose"] == {"x": 1.0, "y": 0.5, "yaw": 3.1} and data["online"] is True


async def test_deliveries_and_trips_are_streamed_and_filtered(live):
    robot_id, robot_headers = live.robot
    async with (
        httpx.AsyncClient(base_url=live.url, timeout=10) as client,
        asyncio.timeout(20),
        client.stream("GET", "/api/v1/stream?types=delivery,trip", headers=live.staff) as response,
    ):
        stream = events(response)
        await anext(stream)
        await client.post(
            f"/api/v1/robots/{robot_id}/state",
            headers=robot_headers,
            json={"layer": "idle", "battery": 1.0, "docked": True},
        )
        body = {
            "sender": "a",
            "recipient": "b",
            "pickup": "Building 2",
            "destination": "Building 4",
        }
        await client.post("/api/v1/deliveries", json=body, headers=live.staff)
        await client.post(f"/api/v1/robots/{robot_id}/request_trip", json={}, headers=robot_headers)
        seen = [await anext(stream) for _ in range(3)]
    assert [(k, d.get("status")) for k, d in seen] == [
        ("delivery", "queued"),
        ("delivery", "assigned"),
        ("trip", "active"),
    ]
    assert seen[2][1]["legs"][0]["route"] == ["B1", "I1", "B2"]


async def test_the_server_stops_cleanly_with_streams_open(live):
    async with (
        httpx.AsyncClient(base_url=live.url, timeout=10) as client,
        asyncio.timeout(20),
        client.stream("GET", "/api/v1/stream", headers=live.staff) as response,
    ):
        stream = events(response)
        await anext(stream)
        assert live.app.state.bus.subscriber_count == 1
        live.stop()
        rest = [item async for item in stream]  # the stream ends instead of hanging
    assert rest == []
    await asyncio.to_thread(live.thread.join, 15)
    assert not live.thread.is_alive()
    assert live.app.state.bus.subscriber_count == 0


async def test_the_stream_needs_credentials_and_known_types(hermes):
    assert_error(await hermes.client.get("/api/v1/stream"), 401)
    response = await hermes.client.get("/api/v1/stream?types=robot,weather", headers=hermes.staff)
    assert_error(response, 422, "invalid", "types")
