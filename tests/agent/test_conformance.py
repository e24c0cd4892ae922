"""Conformance with Jason 3.2: the replay of each shared program must match Jason's trace."""

from __future__ import annotations

import subprocess
import sys

import pytest

from agent.replay import load_agent, replay

PROGRAMS = [("bench", "bench-seed42"), ("hermes", "hermes-seed1"), ("features", "features-seed5")]


@pytest.mark.parametrize(("program", "script"), PROGRAMS)
def test_replay_agrees_with_jason(shared, tmp_path, program, script):
    conf = shared / "conformance"
    agent = load_agent(conf / f"{program}.asl", output=lambda text: None)
    ours = tmp_path / f"{script}.ours"
    with open(conf / f"{script}.percepts") as lines, open(ours, "w") as out:
        for tick, action in replay(agent, lines):
            out.write(f"{tick} {action}\n")
    result = subprocess.run([sys.executable, str(conf / "compare.py"),
                             str(conf / f"{script}.jason-actions"), str(ours)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout[-2000:]
    assert "(100.00%)" in result.stdout


def test_cli_replay_prints_the_trace(shared, tmp_path, capsys):
    import hermes_cli

    conf = shared / "conformance"
    script = tmp_path / "short.percepts"
    script.write_text("".join((conf / "bench-seed42.percepts").read_text().splitlines(True)[:50]))
    assert hermes_cli.main(["agent", "replay", str(conf / "bench.asl"), str(script)]) == 0
    lines = capsys.readouterr().out.splitlines()
    reference = (conf / "bench-seed42.jason-actions").read_text().splitlines()[: len(lines)]
    assert lines and lines == reference


def test_cli_replay_percept_order_arrival_or_jason(tmp_path, capsys):
    import hermes_cli

    program = tmp_path / "order.asl"
    program.write_text("+a <- report(a).\n+b <- report(b).\n")
    traces = {}
    for line in ("a;b", "b;a"):
        script = tmp_path / "p.percepts"
        script.write_text(line + "\n\n")
        for order in ("jason", "arrival"):
            assert hermes_cli.main(["agent", "replay", str(program), str(script),
                                    "--percept-order", order]) == 0
            traces[line, order] = capsys.readouterr().out.splitlines()
    assert traces["a;b", "arrival"] == ["0 report(a)", "1 report(b)"]
    assert traces["b;a", "arrival"] == ["0 report(b)", "1 report(a)"]
    # Jason's order comes from the hash set, whatever order the line lists them in
    assert traces["a;b", "jason"] == traces["b;a", "jason"]


def test_cli_reports_syntax_errors_with_location(tmp_path, capsys):
    import hermes_cli

    bad = tmp_path / "bad.asl"
    bad.write_text("+!g <- a(.\n")
    empty = tmp_path / "empty.percepts"
    empty.write_text("\n")
    assert hermes_cli.main(["agent", "replay", str(bad), str(empty)]) == 1
    assert f"{bad}:1:10:" in capsys.readouterr().err


def test_cli_stats_summarises_and_plots(shared, tmp_path, capsys):
    import hermes_cli

    conf = shared / "conformance"
    script = tmp_path / "short.percepts"
    script.write_text("".join((conf / "bench-seed42.percepts").read_text().splitlines(True)[:200]))
    records = tmp_path / "cycles.jsonl"
    assert hermes_cli.main(["agent", "replay", str(conf / "bench.asl"), str(script),
                            "--out", str(tmp_path / "t"), "--record", str(records)]) == 0
    assert hermes_cli.main(["agent", "stats", str(records)]) == 0
    out = capsys.readouterr().out
    assert "deliberate" in out and "p99" in out and "slowest" in out
    png = tmp_path / "cycles.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_reports_a_bad_percept_with_its_line(shared, tmp_path, capsys):
    import hermes_cli

    script = tmp_path / "bad.percepts"
    script.write_text("facingWall(0.4,1.0)\n\nfacingWall(0.4,\n")
    code = hermes_cli.main(["agent", "replay", str(shared / "conformance" / "hermes.asl"),
                            str(script)])
    assert code == 1
    assert f"{script}:3:" in capsys.readouterr().err


def test_cli_missing_files_and_bad_records_get_one_line_errors(tmp_path, capsys):
    import hermes_cli

    missing = tmp_path / "missing.asl"
    assert hermes_cli.main(["agent", "replay", str(missing), str(tmp_path / "p")]) == 1
    assert capsys.readouterr().err == f"hermes: error: {missing}: No such file or directory\n"
    records = tmp_path / "cycles.jsonl"
    records.write_text('{"sense_ns": 1, "deliberate_ns": 2, "act_ns": 3}\n{"sense_ns": \n')
    assert hermes_cli.main(["agent", "stats", str(records)]) == 1
    assert capsys.readouterr().err.startswith(f"error: {records}:2: not JSON")
    records.write_text('{"sense_ns": 1}\n')
    assert hermes_cli.main(["agent", "stats", str(records)]) == 1
    assert f"{records}:1: not a cycle record" in capsys.readouterr().err
