"""Whole trips on the campus map: real deliveries through the real server (in-process over
httpx's ASGI transport, on the simulation's clock), a fleet of Hermes agents in lock-step.

Run: .venv/bin/python bench/bench_trips.py [--robots 3] [--seed 1] [--out bench/out]
Prints, per delivery leg (pickup dock to destination dock, from `delivering` to
`awaiting_receipt`), the time taken against the shortest route at the robot's cruise speed
(the baseline, 0.306 m/s: the Create 3's top speed), and the fleet's collisions per km
driven; draws trips.png into --out.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import shutil
import statistics
import sys
import tempfile
import time
from datetime import UTC, datetime, timedelta
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import httpx  # noqa: E402
import networkx as nx  # noqa: E402

from robot_client.config import load_config  # noqa: E402
from robot_client.fleet import Fleet, build_robots, place_at_docks  # noqa: E402
from robot_client.registry import register  # noqa: E402
from server.app import create_app, run_sweep  # noqa: E402
from server.migrate import upgrade  # noqa: E402
from server.services import maps, staff  # noqa: E402
from server.settings import Settings  # noqa: E402
from sim.simulator import SimConfig, Simulator  # noqa: E402
from sim.tunnel_map import load_map, shipped_map_path  # noqa: E402
from sim.world import build_world  # noqa: E402

START = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)
UC = "UC (Nideyinan)"
# Robots live at docks no parcel uses (a dock holds one robot); the parcels criss-cross.
HOMES = ["Richcraft", "CanalDock", "AzrieliToryDock"]
PARCELS = [("Steacie", UC), ("Loeb", "Southam"), ("Nicol", "Mackenzie/Minto"),
           (UC, "Steacie"), ("Southam", "Library"), ("CTTC", "Frontenac")]


def route_lengths(map_file: dict) -> nx.Graph:
    """The tunnels as a graph weighted by their lengths, from the map file."""
    graph = nx.Graph()
    for t in map_file["tunnels"]:
        if t.get("open", True):
            graph.add_edge(t["a"], t["b"], length=t["length_m"])
    return graph


async def deliver(robots: int, seed: int, db: Path) -> tuple[list[dict], Simulator, float]:
    """Runs the parcels to `delivered`; the deliveries, the world, and the wall time taken."""
    map_file = json.loads(shipped_map_path("carleton").read_text())
    sim = Simulator(build_world(load_map(shipped_map_path("carleton"))), [], seed=seed,
                    config=SimConfig())
    clock = lambda: START + timedelta(seconds=sim.now_s)  # noqa: E731
    settings = Settings(database_url=f"sqlite:///{db}", background_sweep=False,
                        load_dwell_s=5.0, receipt_dwell_s=5.0, return_to_dock=True)
    app = create_app(settings, clock=clock)
    async with app.router.lifespan_context(app), httpx.AsyncClient(
            transport=httpx.ASGITransport(app=app), base_url="http://hermes") as client:
        with app.state.session_factory() as session:
            maps.import_map(session=session, data=map_file, now=clock(), source="bench")
            _row, key = staff.create_api_key(session=session, name="bench", admin=True,
                                             now=clock())
        headers = {"Authorization": f"Bearer {key}"}
        homes = HOMES[:robots]
        registered = await register(client, key, [f"robot-{i + 1}" for i in range(robots)], homes)
        place_at_docks(sim, homes)
        fleet = Fleet(sim, build_robots(sim, client, registered, load_config(), seed))
        await fleet.announce()
        for pickup, destination in PARCELS:
            body = {"sender": "Mail room", "recipient": "Dr. Ada", "pickup": pickup,
                    "destination": destination}
            assert (await client.post("/api/v1/deliveries", json=body,
                                      headers=headers)).status_code == 201

        async def all_delivered() -> bool:
            await asyncio.to_thread(run_sweep, app)
            found = (await client.get("/api/v1/deliveries", headers=headers)).json()
            done = sum(d["status"] == "delivered" for d in found)
            if sim.now_s % 200 < 20:
                print(f"  {sim.now_s:6.0f} s simulated: {done}/{len(found)} delivered",
                      flush=True)
            return done == len(found)

        started = time.perf_counter()
        done = await fleet.run(20_000, until=all_delivered, check_every_s=20)
        wall_s = time.perf_counter() - started
        await fleet.close()
        deliveries = (await client.get("/api/v1/deliveries", headers=headers)).json()
    if not done:
        print("not every parcel was delivered within 20,000 simulated seconds")
    return deliveries, sim, wall_s


def legs(deliveries: list[dict], map_file: dict, cruise_mps: float) -> list[dict]:
    """Each delivered parcel's delivery leg against its shortest route at cruise speed."""
    graph, buildings = route_lengths(map_file), load_map(shipped_map_path("carleton")).buildings()
    rows = []
    for d in deliveries:
        at = {s: datetime.fromisoformat(v) for s, v in d["timestamps"].items()}
        if "delivering" not in at or "awaiting_receipt" not in at:
            continue
        metres = nx.shortest_path_length(graph, buildings[d["pickup"]],
                                         buildings[d["destination"]], weight="length")
        taken = (at["awaiting_receipt"] - at["delivering"]).total_seconds()
        rows.append({"id": d["id"], "from": d["pickup"], "to": d["destination"], "route_m": metres,
                     "baseline_s": metres / cruise_mps, "taken_s": taken,
                     "ratio": taken / (metres / cruise_mps)})
    return rows


def plot(rows: list[dict], path: Path) -> None:
    """Trip time against the shortest route's time at cruise speed, with the y = x line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 5))
    xs, ys = [r["baseline_s"] for r in rows], [r["taken_s"] for r in rows]
    ax.scatter(xs, ys, color="#3b6ea5")
    for r in rows:
        ax.annotate(f"{r['from']} > {r['to']}", (r["baseline_s"], r["taken_s"]), fontsize=7,
                    xytext=(4, 4), textcoords="offset points")
    top = max(xs + ys) * 1.1
    ax.plot([0, top], [0, top], color="black", lw=1, label="shortest route at cruise speed")
    ax.set_xlabel("shortest route at 0.306 m/s [s]")
    ax.set_ylabel("delivery leg taken [s]")
    ax.legend(loc="upper left")
    ax.set_title("Whole trips on the campus map")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=3, choices=(1, 2, 3))
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", default=str(Path(__file__).resolve().parent / "out"))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(tmp) / "hermes.db"
        upgrade(f"sqlite:///{db}")
        deliveries, sim, wall_s = asyncio.run(deliver(args.robots, args.seed, db))
        shutil.rmtree(tmp, ignore_errors=True)
    map_file = json.loads(shipped_map_path("carleton").read_text())
    cruise = sim.config.body.max_speed_mps
    rows = legs(deliveries, map_file, cruise)
    for r in rows:
        print(f"#{r['id']} {r['from']:>16} -> {r['to']:<16} {r['route_m']:6.0f} m  shortest "
              f"{r['baseline_s']:6.0f} s  taken {r['taken_s']:6.0f} s  x{r['ratio']:.2f}")
    km = float(sim.distance_m.sum()) / 1000.0
    hits = int(sim.collisions.sum())
    delivered = sum(d["status"] == "delivered" for d in deliveries)
    print(f"{delivered}/{len(deliveries)} delivered in {sim.now_s:.0f} simulated s "
          f"({wall_s:.0f} s wall, {sim.now_s / wall_s:.1f}x real time), {args.robots} robots")
    if rows:
        ratios = [r["ratio"] for r in rows]
        print(f"delivery leg / shortest route at cruise: mean x{statistics.fmean(ratios):.2f}, "
              f"min x{min(ratios):.2f}, max x{max(ratios):.2f}")
    print(f"collisions: {hits} over {km:.2f} km driven = {hits / km if km else 0:.2f} per km")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if rows:
        plot(rows, out / "trips.png")
        print(f"plot: {out / 'trips.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
