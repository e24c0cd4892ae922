"""`hermes sim` and `hermes map validate`."""

from __future__ import annotations

import json

import pytest

import hermes_cli
from sim.headless import run_headless
from sim.tunnel_map import load_map, shipped_map_path


def test_sim_runs_headless_and_prints_a_summary(capsys):
    code = hermes_cli.main(["sim", "--map", "test-maze", "--robots", "3", "--seconds", "20",
                            "--seed", "4"])
    out = capsys.readouterr().out
    assert code == 0
    assert "map test-maze: 3 robots, seed 4" in out
    # the figures are the simulation's: the same run (same seed) measures the same
    report = run_headless(load_map(shipped_map_path("test-maze")), robots=3, seconds=20.0,
                          seed=4)
    assert f"distance driven: {report.distance_m.sum():.1f} m in all" in out
    collisions = next(line for line in out.splitlines() if line.startswith("collisions:"))
    assert collisions.split()[1] == str(int(report.collisions.sum()))
    assert "simulated 20.0 s in" in out and "x real time" in out


def test_sim_accepts_a_map_file(tmp_path, capsys):
    path = tmp_path / "maze.json"
    path.write_text(shipped_map_path("test-maze").read_text())
    assert hermes_cli.main(["sim", "--map", str(path), "--robots", "1", "--seconds", "2"]) == 0
    assert "1 robots" in capsys.readouterr().out


def test_sim_refuses_a_broken_map(tmp_path, capsys):
    path = tmp_path / "bad.json"
    path.write_text("{")
    assert hermes_cli.main(["sim", "--map", str(path)]) == 1
    assert "invalid JSON" in capsys.readouterr().err


def test_sim_refuses_a_fleet_of_none():
    with pytest.raises(SystemExit) as caught:
        hermes_cli.main(["sim", "--robots", "0"])
    assert caught.value.code == 2


@pytest.mark.parametrize("name", ["test-maze", "carleton"])
def test_map_validate_ok(name, capsys):
    assert hermes_cli.main(["map", "validate", name]) == 0
    assert "OK" in capsys.readouterr().out


def test_map_validate_lists_every_error_with_its_element(tmp_path, capsys):
    data = json.loads(shipped_map_path("test-maze").read_text())
    data["tunnels"][1]["b"] = "B9"
    data["nodes"][0]["kind"] = "hub"
    path = tmp_path / "maze.json"
    path.write_text(json.dumps(data))
    assert hermes_cli.main(["map", "validate", str(path)]) == 1
    out = capsys.readouterr().out
    assert f"{path}: tunnels[1] (I1-B9): field 'b': unknown node 'B9'" in out
    assert f"{path}: nodes[0] (I1): field 'kind' must be one of" in out
    assert "problems" in out


def test_map_validate_reports_bad_json_with_line_and_column(tmp_path, capsys):
    path = tmp_path / "broken.json"
    path.write_text('{"name": "x",\n "nodes": [}\n')
    assert hermes_cli.main(["map", "validate", str(path)]) == 1
    assert f"{path}:2:12" in capsys.readouterr().out


def test_map_validate_missing_file(capsys):
    assert hermes_cli.main(["map", "validate", "no-such-map.json"]) == 1
    assert "cannot read" in capsys.readouterr().out


def test_map_without_action_prints_help(capsys):
    assert hermes_cli.main(["map"]) == 2
    assert "validate" in capsys.readouterr().out


def test_sim_draws_the_tracks_to_a_png(tmp_path, capsys):
    png = tmp_path / "tracks.png"
    assert hermes_cli.main(["sim", "--map", "test-maze", "--robots", "2", "--seconds", "5",
                            "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"tracks drawn to {png}" in capsys.readouterr().out
