"""`hermes demo`: a fresh SQLite database, the campus map, a staff user, the server with its
pages, deliveries submitted now and then, and their progress printed as they move on.

The simulated fleet and the 3D view join in `start_fleet_and_viewer`, the one place they start.
"""

from __future__ import annotations

import random
import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import httpx

DEMO_MAP = "carleton"
PEOPLE = ("Mail room", "Dr. Ada Okafor", "Prof. Lin", "Registrar", "Dean's office",
          "Chemistry stores", "Library loans", "Dr. Amira Haddad", "IT help desk", "Bursary")
NOTES = (None, None, "fragile", "signed for", "ask at the front desk", "exam papers")


@dataclass(frozen=True)
class DemoSetup:
    """What a fresh demo database holds: its URL, the staff sign-in and a key for the traffic."""

    url: str
    user: str
    password: str
    key: str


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
            password, key = _seed(session, now)
    finally:
        engine.dispose()
    return DemoSetup(url, "demo", password, key)


def _seed(session, now: datetime) -> tuple[str, str]:
    """The campus map, the staff user `demo` (an admin) and the traffic's API key."""
    import json

    from server.services import maps, staff
    from sim.tunnel_map import shipped_map_path

    data = json.loads(shipped_map_path(DEMO_MAP).read_text())
    maps.import_map(session=session, data=data, now=now, source=f"{DEMO_MAP}.json")
    _, password = staff.create_user(session=session, name="demo", password=None, admin=True,
                                    now=now)
    _, key = staff.create_api_key(session=session, name="demo-traffic", admin=False, now=now)
    return password, key


def start_fleet_and_viewer(base_url: str, *, seed: int, view_url: str) -> list[Callable[[], None]]:
    """Where the simulated fleet (robot_client/) and the 3D view (`hermes view`) join the demo;
    returns how to stop each. Neither is part of this build yet, so nothing starts here."""
    print("  fleet:    not in this build yet; deliveries wait in the queue for robots")
    print(f"  3D view:  linked from the pages at {view_url} (run `hermes view` when it lands)")
    return []


class Traffic:
    """Submits a delivery now and then through the API, and prints each one's progress."""

    def __init__(self, base_url: str, key: str, *, rng: random.Random, every_s: float) -> None:
        self.client = httpx.Client(base_url=base_url, timeout=10,
                                   headers={"Authorization": f"Bearer {key}"})
        self.rng, self.every_s = rng, every_s
        self.stop = threading.Event()
        self.seen: dict[int, str] = {}
        self.buildings: list[str] = []

    def run(self) -> None:
        """Submits, then watches, until stopped; a failed call is printed and retried later."""
        next_at = time.monotonic()
        while not self.stop.is_set():
            try:
                if time.monotonic() >= next_at:
                    self.submit()
                    next_at = time.monotonic() + self.every_s
                self.report()
            except httpx.HTTPError as exc:
                print(f"  (demo traffic: {exc}; retrying)")
            self.stop.wait(min(2.0, self.every_s))
        self.client.close()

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
        self.stoppers = start_fleet_and_viewer(base_url, seed=self.args.seed,
                                               view_url=self.args.view_url)
        print(f"  a delivery is submitted every {self.args.every:g} s; their progress follows",
              flush=True)
        self.traffic = Traffic(base_url, self.setup.key, rng=random.Random(self.args.seed),
                               every_s=self.args.every)
        self._start(self.traffic.run)

    def _start(self, target: Callable[[], None]) -> None:
        thread = threading.Thread(target=target, daemon=True)
        self.threads.append(thread)
        thread.start()

    def stop(self) -> None:
        """Stops the traffic, the fleet and the viewer (the server has stopped already)."""
        if self.traffic is not None:
            self.traffic.stop.set()
        for stop in reversed(self.stoppers):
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
    import uvicorn

    from server.app import create_app
    from server.settings import Settings

    settings = Settings(database_url=setup.url, load_dwell_s=args.dwell,
                        receipt_dwell_s=args.dwell)
    app = create_app(settings)
    args.view_url = app.state.view3d_url = args.view_url or app.state.view3d_url
    config = uvicorn.Config(app, host=args.host, port=args.port, log_level="warning",
                            timeout_graceful_shutdown=3)
    return uvicorn.Server(config)
