"""`hermes demo`: a fresh SQLite database, the campus map, a staff user, the server with its
pages, a simulated fleet running the Hermes agent, the 3D view, deliveries submitted now and
then, and their progress printed as they move on.

The fleet and the 3D view start in `start_fleet_and_viewer`, and stop before the server does.
"""

from __future__ import annotations

import asyncio
import random
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from urllib.parse import urlsplit

import httpx
import uvicorn

DEMO_MAP = "carleton"
PEOPLE = ("Mail room", "Dr. Ada Okafor", "Prof. Lin", "Registrar", "Dean's office",
          "Chemistry stores", "Library loans", "Dr. Amira Haddad", "IT help desk", "Bursary")
NOTES = (None, None, "fragile", "signed for", "ask at the front desk", "exam papers")


@dataclass(frozen=True)
class DemoSetup:
    """What a fresh demo database holds: its URL, the staff sign-in, a key for the traffic and
    the 3D view, and an admin key for the fleet (which registers its robots)."""

    url: str
    user: str
    password: str
    key: str
    fleet_key: str


def fresh_database(path: Path, *, now: datetime) -> DemoSetup:
    """Replaces the demo's SQLite file with a migrated one holding the map, a user and a key."""
    from server.db import make_engine, make_session_factory
    from server.migrate import upgrade

    for stale in (path, path.with_name(path.name + "-wal"), path.with_name(path.name + "-shm")):
        stale.unlink(missing_ok=True)
    url = f"sqlite:///{path.resolve()}"
    upgrade(url)
    engine = make_engine(url, pool_size=1)
    try:
        with make_session_factory(engine)() as session:
            password, key, fleet_key = _seed(session, now)
    finally:
        engine.dispose()
    return DemoSetup(url, "demo", password, key, fleet_key)


def _seed(session, now: datetime) -> tuple[str, str, str]:
    """The campus map, the staff user `demo` (an admin), the traffic's and the fleet's keys."""
    import json

    from server.services import maps, staff
    from sim.tunnel_map import shipped_map_path

    data = json.loads(shipped_map_path(DEMO_MAP).read_text())
    maps.import_map(session=session, data=data, now=now, source=f"{DEMO_MAP}.json")
    _, password = staff.create_user(session=session, name="demo", password=None, admin=True,
                                    now=now)
    _, key = staff.create_api_key(session=session, name="demo-traffic", admin=False, now=now)
    _, fleet_key = staff.create_api_key(session=session, name="demo-fleet", admin=True, now=now)
    return password, key, fleet_key


def start_fleet_and_viewer(base_url: str, setup: DemoSetup, args) -> list[Callable[[], None]]:
    """Starts the simulated fleet (robots docked at the first docks of the map) and the 3D view
    of the server at `base_url`; returns how to stop each. A view that cannot start (its port
    taken) is reported and left out: the pages and the fleet go on without it."""
    from robot_client.fleet_cli import start_fleet
    from sim.tunnel_map import load_map, shipped_map_path

    campus = load_map(shipped_map_path(DEMO_MAP))
    fleet = start_fleet(base_url, setup.fleet_key, campus, robots=args.robots, seed=args.seed,
                        speed=args.speed, name_prefix="demo")
    print(f"  fleet:    {args.robots} simulated robots running hermes.asl, at {args.speed:g}x "
          "real time", flush=True)
    stoppers: list[Callable[[], None]] = [fleet.stop]
    view_port = urlsplit(args.view_url).port
    view_port = 8080 if view_port is None else view_port
    try:
        from web.view3d import start_view

        view = start_view(base_url, setup.key, args.host, view_port, light=args.light_view)
    except (OSError, httpx.HTTPError, RuntimeError) as exc:
        print(f"  3D view:  could not start on port {view_port} ({exc}); "
              "the pages and the fleet go on", flush=True)
    else:
        print(f"  3D view:  {view.url}", flush=True)
        args.view_url = view.url  # the pages link to where it really is (port 0: any free)
        stoppers.append(view.stop)
    return stoppers


ENDED = ("delivered", "cancelled", "failed")


class Traffic:
    """Submits a delivery now and then through the API (while fewer than `max_open` are under
    way, so the queue does not outgrow the fleet), and prints each one's progress."""

    def __init__(self, base_url: str, key: str, *, rng: random.Random, every_s: float,
                 max_open: int) -> None:
        self.client = httpx.Client(base_url=base_url, timeout=10,
                                   headers={"Authorization": f"Bearer {key}"})
        self.rng, self.every_s, self.max_open = rng, every_s, max_open
        self.stop = threading.Event()
        self.seen: dict[int, str] = {}
        self.buildings: list[str] = []

    def run(self) -> None:
        """Submits, then watches, until stopped; a failed call is printed and retried later."""
        next_at = time.monotonic()
        while not self.stop.is_set():
            try:
                if time.monotonic() >= next_at and self.open_count() < self.max_open:
                    self.submit()
                    next_at = time.monotonic() + self.every_s
                self.report()
            except httpx.HTTPError as exc:
                print(f"  (demo traffic: {exc}; retrying)")
            self.stop.wait(min(2.0, self.every_s))
        self.client.close()

    def open_count(self) -> int:
        """How many of the deliveries seen so far have not ended."""
        return sum(status not in ENDED for status in self.seen.values())

    def submit(self) -> None:
        """One delivery between two random buildings of the map."""
        if not self.buildings:
            self.buildings = sorted(self.client.get("/api/v1/map").json()["buildings"])
        pickup, destination = self.rng.sample(self.buildings, 2)
        sender, recipient = self.rng.sample(PEOPLE, 2)
        body = {"sender": sender, "recipient": recipient, "pickup": pickup,
                "destination": destination,
                "priority": "urgent" if self.rng.random() < 0.2 else "normal",
                "note": self.rng.choice(NOTES)}
        answer = self.client.post("/api/v1/deliveries", json=body)
        if answer.status_code != 201:
            print(f"  refused: {pickup} → {destination}: {answer.json()['error']['message']}")

    def report(self) -> None:
        """Prints each delivery whose status changed since the last look, and the totals."""
        changed = False
        for d in reversed(self.client.get("/api/v1/deliveries").json()):
            if self.seen.get(d["id"]) != d["status"]:
                self.seen[d["id"]] = d["status"]
                changed = True
                print(f"{_clock()} delivery #{d['id']} {d['pickup']} → {d['destination']}: "
                      f"{d['status'].replace('_', ' ')}", flush=True)
        if changed:
            print(f"{_clock()}   {_totals(self.seen)}", flush=True)


def _totals(seen: dict[int, str]) -> str:
    counts: dict[str, int] = {}
    for status in seen.values():
        counts[status] = counts.get(status, 0) + 1
    return ", ".join(f"{n} {s.replace('_', ' ')}" for s, n in sorted(counts.items()))


def _clock() -> str:
    return datetime.now().strftime("%H:%M:%S")


def port_free(host: str, port: int) -> bool:
    """Whether the address can be listened on now (port 0: always). Like uvicorn, the probe
    reuses an address a closed server left waiting (TIME_WAIT), so a second demo may start."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((host, port))
        except OSError:
            return False
    return True


class DemoServer(uvicorn.Server):
    """uvicorn's server, running `before_shutdown` (in a thread) before it stops serving, so the
    fleet's and the view's last calls are still answered."""

    before_shutdown: Callable[[], None] | None = None

    async def shutdown(self, sockets=None) -> None:
        """Runs `before_shutdown`, then uvicorn's own shutdown."""
        if self.before_shutdown is not None:
            await asyncio.to_thread(self.before_shutdown)
        await super().shutdown(sockets)


class DemoRun:
    """One run of the demo: the server in the foreground, the rest started once it listens."""

    def __init__(self, args, setup: DemoSetup, server) -> None:
        self.args, self.setup, self.server = args, setup, server
        self.stoppers: list[Callable[[], None]] = []
        self.traffic: Traffic | None = None
        self.threads: list[threading.Thread] = []

    def when_listening(self) -> None:
        """Waits for the server to listen, prints where everything is, and starts the rest."""
        while not self.server.started:
            if self.server.should_exit:
                return
            time.sleep(0.05)
        port = self.server.servers[0].sockets[0].getsockname()[1]
        base_url = f"http://{self.args.host}:{port}"
        print(f"Hermes demo is running (Ctrl-C stops it):\n"
              f"  pages:    {base_url}/  sign in as {self.setup.user!r}, "
              f"password {self.setup.password!r}\n"
              f"  live map: {base_url}/map\n  API docs: {base_url}/docs", flush=True)
        self.stoppers = start_fleet_and_viewer(base_url, self.setup, self.args)
        self.server.config.app.state.view3d_url = self.args.view_url
        print(f"  a delivery is submitted every {self.args.every:g} s while fewer than "
              f"{2 * self.args.robots} are under way; their progress follows", flush=True)
        self.traffic = Traffic(base_url, self.setup.key, rng=random.Random(self.args.seed),
                               every_s=self.args.every, max_open=2 * self.args.robots)
        self._start(self.traffic.run)

    def _start(self, target: Callable[[], None]) -> None:
        thread = threading.Thread(target=target, daemon=True)
        self.threads.append(thread)
        thread.start()

    def stop(self) -> None:
        """Stops the traffic, the fleet and the viewer, while the server still answers their
        last calls (called again once it has stopped, it does nothing more)."""
        if self.traffic is not None:
            self.traffic.stop.set()
        stoppers, self.stoppers = self.stoppers, []
        for stop in reversed(stoppers):
            stop()
        for thread in self.threads:
            thread.join(timeout=15)


def run(args) -> int:
    """Runs the demo until Ctrl-C; the exit status."""
    import sys

    if not port_free(args.host, args.port):
        print(f"hermes demo: {args.host}:{args.port} is in use (another demo or server?); "
              "choose another port with --port", file=sys.stderr)
        return 1
    setup = fresh_database(Path(args.db), now=datetime.now(UTC))
    print(f"fresh demo database {args.db} with the {DEMO_MAP!r} map and the staff user "
          f"{setup.user!r}", flush=True)
    demo = DemoRun(args, setup, _server(args, setup))
    demo.server.before_shutdown = demo.stop
    watcher = threading.Thread(target=demo.when_listening, daemon=True)
    watcher.start()
    try:
        demo.server.run()
    except KeyboardInterrupt:  # uvicorn raises Ctrl-C again once it has shut down
        pass
    finally:
        watcher.join(timeout=5)
        demo.stop()
    print(f"demo stopped; its database stays in {args.db} until the next `hermes demo`")
    return 0


def _server(args, setup: DemoSetup):
    """The uvicorn server of the app on the demo's database (docks confirm by themselves)."""
    from server.app import create_app
    from server.settings import Settings

    settings = Settings(database_url=setup.url, load_dwell_s=args.dwell,
                        receipt_dwell_s=args.dwell)
    app = create_app(settings)
    args.view_url = app.state.view3d_url = args.view_url or app.state.view3d_url
    config = uvicorn.Config(app, host=args.host, port=args.port, log_level="warning",
                            timeout_graceful_shutdown=3)
    return DemoServer(config)
