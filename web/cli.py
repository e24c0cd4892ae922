"""`hermes demo`: the one-command demo of the whole system on a fresh SQLite file."""

from __future__ import annotations

import argparse


def register(subparsers) -> None:
    """Adds `hermes demo` and `hermes view` to the console script."""
    from web.view3d import cli as view_cli

    view_cli.register(subparsers)
    demo = subparsers.add_parser(
        "demo", help="run the demo: the server, its pages, a simulated fleet and the 3D view",
        description="Starts from a fresh SQLite file (replaced on every run) holding the "
                    "Carleton campus map and a staff user whose sign-in is printed, serves the "
                    "API and the staff pages (deliveries, fleet, live map), runs --robots "
                    "simulated robots with their Hermes agents against it and the 3D view "
                    "beside it, submits a delivery now and then, and prints each one's "
                    "progress. Docks confirm loading and "
                    "receipt by themselves after --dwell seconds. Ctrl-C stops it.")
    demo.add_argument("--db", default="hermes-demo.db", help="the demo's SQLite file (%(default)s)")
    demo.add_argument("--host", default="127.0.0.1", help="address to listen on (%(default)s)")
    demo.add_argument("--port", type=int, default=8000, help="port (%(default)s; 0: any free port)")
    demo.add_argument("--every", type=_positive, default=20.0, metavar="S",
                      help="seconds between two submitted deliveries (%(default)s)")
    demo.add_argument("--dwell", type=_positive, default=5.0, metavar="S",
                      help="seconds a robot waits at a dock before loading or receipt is "
                           "confirmed for it (%(default)s)")
    demo.add_argument("--robots", type=int, default=3,
                      help="simulated robots, each at a dock of its own (%(default)s)")
    demo.add_argument("--speed", type=_positive, default=1.0, metavar="K",
                      help="the fleet's simulation at K times the wall clock (%(default)s)")
    demo.add_argument("--light-view", action="store_true",
                      help="a light 3D scene (no shadows), for slow or software-rendered browsers")
    demo.add_argument("--seed", type=int, default=1,
                      help="seed of the submitted deliveries (%(default)s)")
    demo.add_argument("--view-url", metavar="URL",
                      help="the 3D view the pages link to (default: $HERMES_VIEW_URL, else "
                           "`hermes view`'s own address, http://127.0.0.1:8080/)")
    demo.set_defaults(handler=_demo)


def _positive(text: str) -> float:
    value = float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be more than 0, not {text}")
    return value


def _demo(args) -> int:
    from web.demo import run

    return run(args)
