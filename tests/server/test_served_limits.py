"""The request's head bounded below the app, in `hermes serve` itself (issue 15, findings 6 and 7):
over raw sockets to a real server, a long URL is a 414 and a huge header block a 431 in the
contract's body without the server buffering it, and a head stalled past the read timeout a 408
while the robots on other connections are served."""

from __future__ import annotations

import json
import select
import socket
import time

import httpx
import pytest

import hermes_cli
from server.settings import Settings
from tests.served import serve

READ_TIMEOUT_S = 1.0  # short, to keep the stalled-head test fast
HEAD_ROOM = 5 * 1024 * 1024  # what the hostile clients send: far beyond any limit
DEADLINE_S = 30.0


@pytest.fixture(scope="module", params=["httptools", "h11"])
def served(request, tmp_path_factory):
    """One `hermes serve` on a fresh SQLite file with one robot, parsing with each parser it
    offers; yields (host, port, robot)."""
    tmp = tmp_path_factory.mktemp("served")
    db = str(tmp / "s.db")
    robot = _robot(db)
    env = {"HERMES_READ_TIMEOUT_S": str(READ_TIMEOUT_S), "HERMES_HTTP_PARSER": request.param}
    with serve("--db", db, cwd=tmp, env=env) as server:
        host, port = server.url.rsplit("/", 1)[1].split(":")
        yield host, int(port), robot


def _robot(db: str) -> dict:
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert hermes_cli.main(["robots", "create", "r1", "--db", db, "--json"]) == 0
    return json.loads(out.getvalue())


def connect(served) -> socket.socket:
    host, port, _robot = served
    sock = socket.create_connection((host, port), timeout=DEADLINE_S)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 16 * 1024)  # little held in our kernel
    return sock


def read_answer(sock: socket.socket) -> tuple[int, dict[str, str], bytes]:
    """Everything the server sends until it closes: status, headers, body."""
    data = b""
    while chunk := sock.recv(65536):
        data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    status_line, *lines = head.decode("latin-1").split("\r\n")
    headers = dict(line.lower().split(": ", 1) for line in lines)
    return int(status_line.split()[1]), headers, body


def assert_refused(answer, status: int, code: str) -> None:
    got, headers, body = answer
    assert got == status, body
    assert headers["content-type"] == "application/json"
    assert headers["connection"] == "close"
    assert json.loads(body)["error"]["code"] == code


def send_until_answered(sock: socket.socket, head: bytes, line: bytes) -> int:
    """Sends the head, then `line` again and again until the server answers; the bytes sent."""
    sock.sendall(head)
    sent, deadline = len(head), time.monotonic() + DEADLINE_S
    while sent < HEAD_ROOM and time.monotonic() < deadline:
        readable, writable, _ = select.select([sock], [sock], [], 1.0)
        if readable:
            break
        if writable:
            sent += sock.send(line)
    return sent


def test_a_long_url_is_a_414_in_the_error_body_and_the_connection_closed(served):
    with connect(served) as sock:
        sock.sendall(b"GET /api/v1/map?q=" + b"a" * 100_000 + b" HTTP/1.1\r\nHost: x\r\n\r\n")
        assert_refused(read_answer(sock), 414, "uri_too_long")


def test_bytes_that_are_not_http_are_a_400_in_the_error_body(served):
    with connect(served) as sock:
        sock.sendall(b"HELLO THERE\r\n\r\n")
        assert_refused(read_answer(sock), 400, "bad_request")


def test_a_huge_header_block_is_a_431_once_past_the_limit_not_after_it_is_read(served):
    limit = Settings().max_header_bytes
    with connect(served) as sock:  # a header block just within the limit reaches the app
        pad = b"x-pad: " + b"a" * (limit - 200) + b"\r\n"
        sock.sendall(
            b"GET /openapi.json HTTP/1.1\r\nHost: x\r\nConnection: close\r\n" + pad + b"\r\n"
        )
        assert read_answer(sock)[0] == 200
    line = b"x-pad: " + b"a" * 1000 + b"\r\n"
    with connect(served) as sock:
        sent = send_until_answered(sock, b"GET /api/v1/map HTTP/1.1\r\nHost: x\r\n", line)
        assert_refused(read_answer(sock), 431, "headers_too_large")
    # answered with a fifth of the 5 MB sent: the rest was never taken (kernel buffers and one
    # socket read of the server account for what was sent beyond the 16 KiB limit)
    assert sent < HEAD_ROOM / 5, sent


def test_each_request_on_a_kept_alive_connection_has_the_whole_header_limit(served):
    limit = Settings().max_header_bytes
    pad = {"x-pad": "a" * (limit * 3 // 5)}  # two of them together would be past the limit
    host, port, _robot = served
    with httpx.Client(base_url=f"http://{host}:{port}", timeout=10) as client:
        answers = [client.get("/openapi.json", headers=pad) for _ in range(3)]
    assert [answer.status_code for answer in answers] == [200, 200, 200]
    assert len({answer.extensions["network_stream"] for answer in answers}) == 1


def test_a_stalled_head_is_a_408_after_the_read_timeout_while_robots_are_served(served):
    _host, _port, robot = served
    base = f"http://{served[0]}:{served[1]}"
    heartbeat = {"layer": "intersection", "battery": 0.8, "docked": False}
    auth = {"Authorization": f"Bearer {robot['token']}"}
    answered_meanwhile = 0
    with connect(served) as slow, httpx.Client(base_url=base, headers=auth, timeout=10) as honest:
        slow.sendall(b"POST /api/v1/robots/1/state HTTP/1.1\r\nHost: x\r\nAuthoriz")
        deadline = time.monotonic() + DEADLINE_S
        while not select.select([slow], [], [], 0.05)[0] and time.monotonic() < deadline:
            response = honest.post(f"/api/v1/robots/{robot['id']}/state", json=heartbeat)
            assert response.status_code == 200, response.text
            answered_meanwhile += not select.select([slow], [], [], 0)[0]
        assert_refused(read_answer(slow), 408, "request_timeout")
    assert answered_meanwhile > 0


def test_a_connection_that_sends_nothing_is_closed_after_the_read_timeout(served):
    with connect(served) as sock:
        assert sock.recv(65536) == b""  # closed without an answer: no request was made
