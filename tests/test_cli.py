"""The `hermes` console script collects every package's subcommands."""

from __future__ import annotations

import hermes_cli


def test_help_lists_commands(capsys):
    parser = hermes_cli.build_parser()
    help_text = parser.format_help()
    assert "COMMAND" in help_text


def test_no_command_prints_help_and_fails(capsys):
    assert hermes_cli.main([]) == 2
    assert "usage: hermes" in capsys.readouterr().out


def test_every_package_contributes_its_commands():
    parser = hermes_cli.build_parser()
    for argv in (["agent", "replay", "a.asl", "b"], ["sim"], ["serve"], ["demo"]):
        args = parser.parse_args(argv)
        assert callable(args.handler)


def test_demo_defaults_to_a_sqlite_file():
    args = hermes_cli.build_parser().parse_args(["demo"])
    assert args.db.endswith(".db") and args.port == 8000

