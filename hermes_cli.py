"""The `hermes` console script: one entry point, a subcommand per package.

Each package owns its commands in `<package>/cli.py`, exposing `register(subparsers)`.
Those modules import only argparse at module level, so `hermes --help` stays fast and
`hermes agent ...` never loads the server's dependencies.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# Packages that contribute subcommands, in the order `--help` lists them.
COMMAND_MODULES = ("agent.cli", "sim.cli", "server.cli", "robot_client.cli", "web.cli")


def build_parser() -> argparse.ArgumentParser:
    """Builds the top-level parser from every package's `register` function."""
    parser = argparse.ArgumentParser(
        prog="hermes",
        description="Campus mail robots: dispatch server, AgentSpeak agents, tunnel simulator.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
            continue
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Runs one `hermes` subcommand and returns its exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = getattr(args, "handler", None)
    if handler is None:
        parser.print_help()
        return 2
    try:
        return int(handler(args) or 0)
    except OSError as exc:  # a file that cannot be read or written: say which, no traceback
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"hermes: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
