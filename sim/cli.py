"""`hermes sim` (a headless fleet run) and `hermes map validate FILE`.

Only argparse and the stdlib at module level: the simulator loads inside the handlers.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    """Adds the `sim` and `map` commands."""
    _register_sim(subparsers)
    _register_map(subparsers)


def _register_sim(subparsers) -> None:
    parser = subparsers.add_parser(
        "sim",
        help="run the tunnel simulator headless with scripted robots",
        description="Runs a fleet of simulated Create 3 robots in a tunnel map, headless, each "
        "following its right-hand wall on its LiDAR, and prints a summary.",
    )
    parser.add_argument("--map", default="carleton",
                        help="a map file, or a shipped map's name (test-maze, carleton); "
                        "default: carleton")
    parser.add_argument("--robots", type=_positive_int, default=10, help="fleet size (default 10)")
    parser.add_argument("--seconds", type=_positive_float, default=None,
                        help="simulated seconds to run (default 60; with --server, until "
                        "interrupted)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--realtime", action="store_true",
                        help="pace the run to the wall clock instead of running flat out")
    parser.add_argument("--backend", choices=("numba", "numpy"), default="numba",
                        help="LiDAR ray casting: numba grid walk (default) or pure NumPy")
    parser.add_argument("--plot", metavar="PNG",
                        help="also draw the tunnels and every robot's track to this PNG file")
    _add_fleet_options(parser)
    parser.set_defaults(handler=run_sim)


def _add_fleet_options(parser) -> None:
    """With --server, the robots are real clients with Hermes agents (robot_client/)."""
    fleet = parser.add_argument_group(
        "delivering for a dispatch server",
        "With --server, each robot runs the Hermes agent and a robot client against a running "
        "`hermes serve` on the same map: the robots are registered with the admin key (or "
        "reused, by name, with the tokens kept in --tokens), placed docked at their home docks, "
        "and deliver the mail submitted to the server. Loading and receipt are confirmed by "
        "staff, or by the server's dwell settings (hermes serve --load-dwell S "
        "--receipt-dwell S).")
    fleet.add_argument("--server", metavar="URL", help="the dispatch server, e.g. "
                       "http://127.0.0.1:8000")
    fleet.add_argument("--key", metavar="API_KEY", help="an admin API key (hermes keys create)")
    fleet.add_argument("--speed", type=_positive_float, default=None, metavar="K",
                       help="pace the simulation at K times the wall clock (default 1)")
    fleet.add_argument("--tokens", metavar="FILE", default=".hermes-robots.json",
                       help="where the robots' tokens are kept between runs "
                       "(default .hermes-robots.json)")
    fleet.add_argument("--until-delivered", action="store_true",
                       help="stop once every delivery on the server is delivered")
    fleet.add_argument("--name-prefix", default="sim", help="robot names: PREFIX-1, PREFIX-2, ...")
    fleet.add_argument("--config", metavar="TOML", help="the robots' configuration (default: "
                       "robot_client/robot.toml)")


def _register_map(subparsers) -> None:
    parser = subparsers.add_parser("map", help="check tunnel-map files",
                                   description="Tools for tunnel-map files.")
    commands = parser.add_subparsers(dest="map_command", metavar="ACTION")
    validate = commands.add_parser(
        "validate", help="check a map file and list every problem",
        description="Checks a tunnel-map file against the map format; prints OK, or every "
        "problem with the element it concerns, and exits 1 if there are any.")
    validate.add_argument("file", help="the map file (JSON), or a shipped map's name")
    validate.set_defaults(handler=validate_map_file)
    parser.set_defaults(handler=lambda args: _usage(parser))


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def _positive_int(text: str) -> int:
    value = int(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive whole number, not {text}")
    return value


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be a positive number, not {text}")
    return value


def _map_path(name: str) -> Path:
    """A file path as given, or a shipped map's file when `name` is not a file."""
    from sim.tunnel_map import map_path

    return map_path(name)


def validate_map_file(args: argparse.Namespace) -> int:
    """Prints OK, or each problem of the map file with its element; 1 when there are any."""
    from sim.tunnel_map import MapError, load_map

    path = _map_path(args.file)
    try:
        m = load_map(path)
    except MapError as exc:
        print(exc)
        print(f"{path}: {len(exc.issues)} problem{'s' if len(exc.issues) != 1 else ''}")
        return 1
    print(f"{path}: OK ({len(m.nodes)} nodes, {len(m.tunnels)} tunnels, "
          f"{len(m.obstacles)} obstacles)")
    return 0


def run_sim(args: argparse.Namespace) -> int:
    """Runs the fleet headless, printing progress on long runs and a summary."""
    from sim.tunnel_map import MapError, load_map

    try:
        m = load_map(_map_path(args.map))
    except MapError as exc:
        print(exc, file=sys.stderr)
        return 1
    if args.server:
        if not args.key:
            print("hermes sim: error: --server needs --key (an admin API key)", file=sys.stderr)
            return 2
        from robot_client.fleet_cli import run_fleet  # agents and HTTP live in robot_client/

        return run_fleet(args, m)
    from sim.headless import run_headless

    args.seconds = 60.0 if args.seconds is None else args.seconds
    report = run_headless(m, robots=args.robots, seconds=args.seconds, seed=args.seed,
                          realtime=args.realtime, backend=args.backend, progress=_progress)
    print(report.summary())
    if args.plot:
        from sim.plot import plot_tracks
        from sim.world import build_world

        title = f"{m.name}: {args.robots} robots, {report.sim_s:.0f} s, seed {args.seed}"
        print(f"tracks drawn to {plot_tracks(build_world(m), report.tracks, args.plot, title)}")
    return 0


def _progress(sim_s: float, total_s: float, wall_s: float) -> None:
    print(f"  {sim_s:7.1f} / {total_s:.1f} s simulated, {wall_s:6.1f} s wall "
          f"({sim_s / max(wall_s, 1e-9):.1f}x real time)", file=sys.stderr, flush=True)


