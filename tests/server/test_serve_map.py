"""`hermes serve --map FILE`: the file given by path is imported and served, once; a file that
cannot be imported stops the server before it listens, naming the file."""

from __future__ import annotations

import json
import subprocess
import sys

import httpx
import pytest

import hermes_cli
from tests.served import serve
from tests.server.map_files import (
    file_nodes,
    file_tunnels,
    served_nodes,
    served_tunnels,
    shipped,
)


def annex_map() -> dict:
    """A map unlike the shipped ones: the test maze without B5, renamed, one tunnel closed."""
    data = shipped("test-maze")
    data["name"] = "annex"
    data["nodes"] = [n for n in data["nodes"] if n["name"] != "B5"]
    data["tunnels"] = [t for t in data["tunnels"] if t["b"] != "B5"]
    data["tunnels"][-1]["open"] = False
    return data


def staff_key(db: str, capsys) -> dict[str, str]:
    assert hermes_cli.main(["keys", "create", "tool", "--db", db, "--json"]) == 0
    return {"Authorization": f"Bearer {json.loads(capsys.readouterr().out)['key']}"}


@pytest.mark.slow
def test_serve_imports_the_map_file_it_is_given_and_keeps_it(tmp_path, capsys):
    db, annex = str(tmp_path / "s.db"), tmp_path / "annex.json"
    annex.write_text(json.dumps(annex_map()))
    headers = staff_key(db, capsys)
    with serve("--db", db, "--map", str(annex), cwd=tmp_path) as first:
        answer = httpx.get(f"{first.url}/api/v1/map", headers=headers, timeout=10).json()
    assert f"imported map 'annex' from {annex}: 6 nodes, 5 tunnels" in first.output
    assert answer["name"] == "annex"
    assert served_nodes(answer) == file_nodes(annex_map())
    assert served_tunnels(answer) == file_tunnels(annex_map())
    other = str(tmp_path / "other.json")
    (tmp_path / "other.json").write_text(json.dumps(shipped("carleton")))
    with serve("--db", db, "--map", other, cwd=tmp_path) as second:  # a map is stored already
        again = httpx.get(f"{second.url}/api/v1/map", headers=headers, timeout=10).json()
    assert again == answer and "imported map" not in second.output


UNREACHED = {
    "name": "x",
    "tunnel_width_m": 3.0,
    "nodes": [{"name": "A", "kind": "intersection", "x": 0, "y": 0}],
    "tunnels": [{"a": "A", "side_a": "east", "b": "Q", "side_b": "west", "length_m": 5}],
}


@pytest.mark.parametrize(
    ("content", "said"),
    [(None, "No such file"), (UNREACHED, "tunnels[0] (A-Q): field 'b': unknown node 'Q'")],
)
def test_serve_refuses_a_map_it_cannot_import_naming_the_file(tmp_path, content, said):
    path = tmp_path / "campus.json"
    if content is not None:
        path.write_text(json.dumps(content))
    args = ["--port", "0", "--db", str(tmp_path / "s.db"), "--map", str(path)]
    command = [sys.executable, "-m", "hermes_cli", "serve", *args]
    done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=30)
    assert done.returncode == 1 and "Uvicorn running" not in done.stderr
    assert f"cannot import map {path}" in done.stderr and said in done.stderr
