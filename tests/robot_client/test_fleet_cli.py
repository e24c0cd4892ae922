"""`hermes sim --server`: its errors, and a fleet delivering for a real `hermes serve`."""

from __future__ import annotations

import json
import subprocess
import sys

import httpx
import pytest

from hermes_cli import main
from sim.tunnel_map import shipped_map_path
from tests.served import serve


def test_a_fleet_needs_the_admin_key(capsys):
    assert main(["sim", "--server", "http://127.0.0.1:9", "--map", "test-maze"]) == 2
    assert "--server needs --key" in capsys.readouterr().err


def test_an_unreachable_server_is_named(capsys, tmp_path):
    code = main(["sim", "--server", "http://127.0.0.1:9", "--key", "hk_x", "--map", "test-maze",
                 "--robots", "1", "--tokens", str(tmp_path / "t.json")])
    assert code == 1
    assert "cannot reach http://127.0.0.1:9" in capsys.readouterr().err


@pytest.fixture
def served(tmp_path):
    """A real `hermes serve` on the test maze (dwell 1 s), and an admin key."""
    db = f"sqlite:///{tmp_path / 'hermes.db'}"
    key = json.loads(subprocess.run(
        [sys.executable, "-m", "hermes_cli", "keys", "create", "fleet", "--admin", "--json",
         "--db", db], check=True, capture_output=True, text=True).stdout)["key"]
    args = ("--db", db, "--map", str(shipped_map_path("test-maze")), "--load-dwell", "1",
            "--receipt-dwell", "1")
    with serve(*args, cwd=tmp_path) as server:
        yield server.url, key


def test_the_fleet_delivers_mail_submitted_to_a_running_server(served, tmp_path, capsys):
    url, key = served
    body = {"sender": "Mail room", "recipient": "Dr. Ada", "pickup": "Building 1",
            "destination": "Building 3"}
    headers = {"Authorization": f"Bearer {key}"}
    assert httpx.post(f"{url}/api/v1/deliveries", json=body, headers=headers).status_code == 201
    code = main(["sim", "--server", url, "--key", key, "--map", "test-maze", "--robots", "2",
                 "--speed", "25", "--seconds", "900", "--until-delivered",
                 "--tokens", str(tmp_path / "tokens.json")])
    out = capsys.readouterr().out
    assert code == 0 and "deliveries: 1/1 delivered" in out
    [delivery] = httpx.get(f"{url}/api/v1/deliveries", headers=headers).json()
    assert delivery["status"] == "delivered"
