"""What the 3D view's tests share: the real dispatch server on a real port, with the campus map,
and stream messages built by the server's own schemas."""

from __future__ import annotations

import json
import signal
import socket
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import uvicorn
from sse_starlette.sse import AppStatus

from server.app import create_app
from server.migrate import upgrade
from server.schemas import DeliveryRead, LegRead, RobotRead, TripRead
from server.services import maps, robots, staff
from server.settings import Settings
from sim.tunnel_map import shipped_map_path
from tests.server.conftest import FakeClock

NOW = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)


def bound_socket(port: int = 0) -> socket.socket:
    """A listening-ready socket on 127.0.0.1 (port 0: the system picks a free one)."""
    sock = socket.socket()
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind(("127.0.0.1", port))
    return sock


class LiveServer:
    """The app served by uvicorn in a thread, on a socket bound here and kept (no port race)."""

    def __init__(self, app, port: int = 0) -> None:
        self.app, self.sock = app, bound_socket(port)
        self.port = self.sock.getsockname()[1]
        self.url = f"http://127.0.0.1:{self.port}"
        config = uvicorn.Config(app, log_level="warning")
        self.server = uvicorn.Server(config)
        self.thread = threading.Thread(target=self.server.run, args=([self.sock],), daemon=True)

    def start(self, timeout_s: float = 15.0) -> LiveServer:
        """Starts serving; returns once uvicorn is listening."""
        self.thread.start()
        deadline = time.monotonic() + timeout_s
        while not self.server.started:
            if time.monotonic() > deadline or not self.thread.is_alive():
                raise RuntimeError("the dispatch server did not start")
            time.sleep(0.02)
        return self

    def stop(self) -> None:
        """Stops it the way Ctrl-C does, and waits for the thread."""
        if self.thread.is_alive():
            self.server.handle_exit(signal.SIGINT, None)
            self.thread.join(15)
        self.sock.close()
        AppStatus.should_exit = False  # sse-starlette's flag is process-wide


@dataclass
class Campus:
    """A running server on the campus map, with a staff key and one robot."""

    live: LiveServer
    db_path: Path
    settings: Settings
    clock: FakeClock
    key: str
    robot_id: int
    robot_token: str

    def restart(self) -> LiveServer:
        """A new server on the same database and port, after `live.stop()`."""
        app = create_app(self.settings, clock=self.clock)
        return LiveServer(app, port=self.live.port).start()

    @property
    def robot_headers(self) -> dict[str, str]:
        return {"Authorization": f"Bearer {self.robot_token}"}


@contextmanager
def serve_campus(tmp_path: Path) -> Iterator[Campus]:
    """The dispatch server on a fresh SQLite file with the campus map, a key and robot `atlas`."""
    db_path = tmp_path / "hermes.db"
    upgrade(f"sqlite:///{db_path}")
    settings = Settings(database_url=f"sqlite:///{db_path}", background_sweep=False)
    clock = FakeClock()
    live = LiveServer(create_app(settings, clock=clock)).start()
    campus = Campus(live, db_path, settings, clock, *_stock(live.app, clock))
    try:
        yield campus
    finally:
        campus.live.stop()


def _stock(app, clock: FakeClock) -> tuple[str, int, str]:
    """Imports the campus map; creates an admin key and a robot docked at LoebDock."""
    data = json.loads(shipped_map_path("carleton").read_text())
    with app.state.session_factory() as session:
        maps.import_map(session=session, data=data, now=clock(), source="carleton.json")
        _row, key = staff.create_api_key(session=session, name="view", admin=True, now=clock())
        view = app.state.map_cache.view(session)
        robot, token = robots.create_robot(
            session=session, name="atlas", home="LoebDock", now=clock(), view=view
        )
        return key, robot.id, token


def robot_message(robot_id=1, name="atlas", pose=None, **fields) -> dict:
    """A `robot` event's data exactly as the server builds it (its own schema)."""
    values = dict(id=robot_id, name=name, online=True, last_seen_at=NOW, layer="idle",
                  battery=0.9, docked=True, last_beacon="LoebDock", pose=pose, home="LoebDock",
                  trip_id=None, state="idle")
    return RobotRead(**{**values, **fields}).model_dump(mode="json")


def delivery_message(delivery_id=1, status="queued", robot_id=None, **fields) -> dict:
    """A `delivery` event's data exactly as the server builds it."""
    values = dict(id=delivery_id, sender="Mail room", recipient="Dr. Ada", pickup="Loeb",
                  destination="Nicol", priority="normal", note=None, status=status, reason=None,
                  created_at=NOW, updated_at=NOW, robot_id=robot_id, trip_id=None,
                  timestamps={}, steps=[])
    return DeliveryRead(**{**values, **fields}).model_dump(mode="json")


def trip_message(trip_id, legs, status="active", robot_id=1) -> dict:
    """A `trip` event's data exactly as the server builds it; `legs` as (status, route)."""
    leg_rows = [LegRead(kind="pickup", to=route[-1], status=leg_status, route=route,
                        started_at=NOW, arrived_at=None, done_at=None)
                for leg_status, route in legs]
    return TripRead(id=str(trip_id), robot_id=robot_id, delivery_id=1, status=status,
                    reason=None, created_at=NOW, ended_at=None, legs=leg_rows).model_dump(
                        mode="json")
