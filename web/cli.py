"""`hermes demo`: the one-command demo, built from the parts that exist so far."""

from __future__ import annotations

import argparse


def register(subparsers) -> None:
    """Adds `hermes demo` and `hermes view` to the console script."""
    from web.view3d import cli as view_cli

    view_cli.register(subparsers)
    demo = subparsers.add_parser(
        "demo", help="run the demo on a SQLite file (the dispatch server on the campus map)",
        description="Runs the dispatch server on a SQLite file with the Carleton campus map and "
                    "simulation dwell times, so deliveries can be submitted and robots can poll "
                    "it at once. The simulated fleet, the web pages and the 3D view join the "
                    "demo as those parts land (see the README).")
    demo.add_argument("--db", default="hermes-demo.db", help="SQLite file (%(default)s)")
    demo.add_argument("--host", default="127.0.0.1", help="address to listen on (%(default)s)")
    demo.add_argument("--port", type=int, default=8000, help="port (%(default)s)")
    demo.set_defaults(handler=_demo)


def serve_args(args: argparse.Namespace) -> argparse.Namespace:
    """The `hermes serve` arguments the demo runs with (parsed by serve's own parser, so every
    option `serve` has gets its default)."""
    import hermes_cli

    return hermes_cli.build_parser().parse_args([
        "serve", "--db", args.db, "--host", args.host, "--port", str(args.port),
        "--load-dwell", "5", "--receipt-dwell", "5",
    ])


def _demo(args) -> int:
    from server.cli import cmd_serve

    print("Hermes demo: dispatch server on the campus map; OpenAPI docs at "
          f"http://{args.host}:{args.port}/docs (Ctrl-C stops it)")
    return cmd_serve(serve_args(args))
