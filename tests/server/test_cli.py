"""The operator commands: `hermes migrate`, `users|keys|robots create`, and `hermes serve`."""

from __future__ import annotations

import json
from pathlib import Path

import httpx
import pytest
from sqlalchemy import create_engine, select
from sqlalchemy.orm import Session

import hermes_cli
from server.models import ApiKey, Robot, User
from server.services.staff import hash_token
from tests.served import serve

REPO = Path(__file__).resolve().parents[2]


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = hermes_cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_the_server_commands_are_listed():
    help_text = hermes_cli.build_parser().format_help()
    for command in ("serve", "migrate", "users", "keys", "robots"):
        assert command in help_text


def test_create_commands_print_their_secret_once_and_store_a_hash(db_url, capsys):
    code, out, _ = run(capsys, "users", "create", "ann", "--admin", "--db", db_url, "--json")
    user = json.loads(out)
    assert code == 0 and user["admin"] is True and len(user["password"]) >= 12
    code, out, _ = run(
        capsys, "users", "create", "bob", "--password", "s3cret", "--db", db_url, "--json"
    )
    assert json.loads(out)["password"] == "s3cret"
    key = json.loads(run(capsys, "keys", "create", "tool", "--db", db_url, "--json")[1])
    robot = json.loads(run(capsys, "robots", "create", "r1", "--db", db_url, "--json")[1])
    assert key["key"].startswith("hk_") and robot["token"].startswith("hr_")
    engine = create_engine(db_url)
    with Session(engine) as session:
        assert session.get(User, user["id"]).name == "ann"
        assert session.get(ApiKey, key["id"]).key_hash == hash_token(key["key"])
        assert session.get(Robot, robot["id"]).token_hash == hash_token(robot["token"])
        assert session.scalars(select(User.password_hash)).all()[0].startswith("$argon2")
    engine.dispose()


def test_text_output_and_duplicates(tmp_path, capsys):
    db = str(tmp_path / "ops.db")
    code, out, _ = run(capsys, "robots", "create", "r1", "--db", db)
    assert code == 0 and "created robot 'r1'" in out and "token: hr_" in out
    code, _, err = run(capsys, "robots", "create", "r1", "--db", db)
    assert code == 1 and "already exists" in err
    code, _, err = run(capsys, "robots", "create", "r2", "--home", "B1", "--db", db)
    assert code == 1 and "no tunnel map" in err


def test_migrate_and_import_a_map(tmp_path, capsys):
    db = str(tmp_path / "m.db")
    maze = REPO / "sim" / "maps" / "test-maze.json"
    code, out, _ = run(capsys, "migrate", "--db", db, "--map", str(maze))
    assert code == 0 and "revision 0005" in out and "imported map 'test-maze'" in out
    code, out, _ = run(capsys, "robots", "create", "r1", "--home", "B1", "--db", db, "--json")
    assert code == 0 and json.loads(out)["name"] == "r1"


def test_map_takes_a_shipped_map_s_name_as_the_simulator_does(tmp_path, capsys):
    code, out, _ = run(capsys, "migrate", "--db", str(tmp_path / "n.db"), "--map", "test-maze")
    assert code == 0 and "imported map 'test-maze'" in out
    code, _, err = run(capsys, "migrate", "--db", str(tmp_path / "x.db"), "--map", "atlantis")
    assert code == 1 and "atlantis" in err


def test_a_broken_map_file_is_refused_with_the_element(tmp_path, capsys):
    broken = tmp_path / "broken.json"
    broken.write_text(
        json.dumps(
            {
                "name": "x",
                "tunnel_width_m": 3.0,
                "nodes": [{"name": "A", "kind": "intersection", "x": 0, "y": 0}],
                "tunnels": [
                    {"a": "A", "side_a": "east", "b": "Q", "side_b": "west", "length_m": 5}
                ],
            }
        )
    )
    code, _, err = run(capsys, "migrate", "--db", str(tmp_path / "b.db"), "--map", str(broken))
    assert code == 1 and "cannot import map" in err and "Q" in err


@pytest.mark.slow
def test_serve_migrates_imports_the_campus_map_and_answers(tmp_path):
    with serve("--db", str(tmp_path / "s.db"), cwd=tmp_path) as served:
        spec = httpx.get(f"{served.url}/openapi.json", timeout=5).json()
        assert "/api/v1/robots/{robot_id}/beacon" in spec["paths"]
        unauth = httpx.get(f"{served.url}/api/v1/map", timeout=5)
        assert unauth.status_code == 401 and unauth.json()["error"]["code"] == "unauthenticated"
    assert "imported map 'carleton'" in served.output


def test_serve_takes_its_dwell_and_fanout_from_the_flags_else_from_the_environment(monkeypatch):
    from server.cli import serve_settings

    parser = hermes_cli.build_parser()
    monkeypatch.setenv("HERMES_LOAD_DWELL_S", "7.5")
    monkeypatch.setenv("HERMES_RECEIPT_DWELL_S", "9")
    plain = serve_settings(parser.parse_args(["serve"]), "sqlite:///x.db")
    assert (plain.load_dwell_s, plain.receipt_dwell_s, plain.stream_fanout) == (7.5, 9.0, False)
    flagged = serve_settings(
        parser.parse_args(["serve", "--load-dwell", "2", "--stream-fanout"]), "sqlite:///x.db"
    )
    assert (flagged.load_dwell_s, flagged.receipt_dwell_s) == (2.0, 9.0)
    assert flagged.stream_fanout
    assert flagged.database_url == "sqlite:///x.db"
