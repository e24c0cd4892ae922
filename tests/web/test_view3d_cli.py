"""`hermes view`: its options, and a clear error when the server cannot be used."""

from __future__ import annotations

import hermes_cli
from tests.web.view3d_support import serve_campus


def test_view_listens_on_localhost_by_default():
    args = hermes_cli.build_parser().parse_args(["view", "--server", "http://10.0.0.5:8000"])
    assert (args.host, args.port, args.light, args.server) == (
        "127.0.0.1", 8080, False, "http://10.0.0.5:8000")
    assert callable(args.handler)


def test_view_of_an_unreachable_server_fails_saying_so(capsys):
    assert hermes_cli.main(["view", "--server", "http://127.0.0.1:9", "--port", "0"]) == 1
    assert "hermes view: error: cannot reach the server at http://127.0.0.1:9" in (
        capsys.readouterr().err)


def test_view_without_a_key_fails_asking_for_one(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("HERMES_API_KEY", raising=False)
    with serve_campus(tmp_path) as campus:
        code = hermes_cli.main(["view", "--server", campus.live.url, "--port", "0"])
    err = capsys.readouterr().err
    assert code == 1 and "/api/v1/map answered 401" in err and "--key" in err
