"""The `hermes` console script collects every package's subcommands."""

from __future__ import annotations

import re
from pathlib import Path

import hermes_cli

REPO = Path(__file__).resolve().parent.parent

# The package that owns each command of README's table
OWNERS = {"agent": "agent", "sim": "sim", "map": "sim", "serve": "server", "migrate": "server",
          "users": "server", "keys": "server", "robots": "server", "demo": "web",
          "view": "web", "experiment": "robot_client"}


def _listed_commands() -> dict[str, str]:
    """The commands `hermes --help` lists, with what it says each does (argparse puts a long
    name's help on the lines below it)."""
    listed, name = {}, None
    for line in hermes_cli.build_parser().format_help().splitlines():
        words = line.split()
        if line.startswith("    ") and not line.startswith("     ") and words:
            name = words[0]
            listed[name] = " ".join(words[1:])
        elif line.startswith("      ") and name is not None:
            listed[name] = f"{listed[name]} {' '.join(words)}".strip()
        else:
            name = None
    return listed


def test_help_lists_every_documented_command_with_what_it_does():
    documented = set(re.findall(r"`hermes ([a-z]+)", (REPO / "README.md").read_text()))
    assert documented == set(OWNERS)
    listed = _listed_commands()
    assert documented <= set(listed)
    assert listed["agent"] == "the AgentSpeak interpreter"
    assert all(len(what.split()) >= 2 for what in listed.values())


def test_no_command_prints_help_and_fails(capsys):
    assert hermes_cli.main([]) == 2
    assert "usage: hermes" in capsys.readouterr().out


def test_every_package_contributes_its_commands():
    parser = hermes_cli.build_parser()
    argv = {"agent": ["agent", "replay", "a.asl", "b"], "map": ["map", "validate", "m.json"],
            "users": ["users", "create", "ann"], "keys": ["keys", "create", "k"],
            "robots": ["robots", "create", "r1"], "view": ["view", "--server", "http://h"]}
    for command, package in OWNERS.items():
        args = parser.parse_args(argv.get(command, [command]))
        assert args.handler.__module__.split(".")[0] == package, command


def test_demo_defaults_to_a_sqlite_file():
    args = hermes_cli.build_parser().parse_args(["demo"])
    assert args.db.endswith(".db") and args.port == 8000

