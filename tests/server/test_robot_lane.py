"""The robots' fast lane answers what the lean path can and hands everything else to the routes,
which answer exactly as they would alone: the same errors, nothing stored twice."""

from __future__ import annotations

import json

from sqlalchemy import func, select

from server.models import Event, Robot


async def _asgi_post(app, path: str, chunks: list[bytes], headers: list[tuple[bytes, bytes]]):
    """A POST straight to the ASGI app with its body in the given chunks: (status, JSON)."""
    scope = {
        "type": "http",
        "asgi": {"version": "3.0"},
        "http_version": "1.1",
        "method": "POST",
        "scheme": "http",
        "path": path,
        "raw_path": path.encode(),
        "query_string": b"",
        "root_path": "",
        "headers": [(b"host", b"hermes"), *headers],
        "client": ("127.0.0.1", 1),
        "server": ("hermes", 80),
    }
    messages = [
        {"type": "http.request", "body": chunk, "more_body": i < len(chunks) - 1}
        for i, chunk in enumerate(chunks)
    ]
    answer: dict = {"body": b""}

    async def receive():
        return messages.pop(0) if messages else {"type": "http.disconnect"}

    async def send(message):
        if message["type"] == "http.response.start":
            answer["status"] = message["status"]
        elif message["type"] == "http.response.body":
            answer["body"] += message.get("body", b"")

    await app(scope, receive, send)
    return answer["status"], json.loads(answer["body"])


def _count(hermes, kind: str) -> int:
    with hermes.db() as session:
        return session.scalar(select(func.count()).select_from(Event).where(Event.kind == kind))


async def test_a_body_in_several_chunks_is_read_whole(hermes):
    robot = hermes.add_robot("r1")
    await hermes.heartbeat(robot)  # online
    body = json.dumps({"layer": "intersection", "battery": 0.5, "docked": False}).encode()
    headers = [
        (b"content-type", b"application/json"),
        (b"authorization", b"Bearer " + robot.token.encode()),
    ]
    status, answer = await _asgi_post(
        hermes.app, robot.path("state"), [body[:7], body[7:20], body[20:]], headers
    )
    assert (status, answer) == (200, {"ok": True})
    with hermes.db() as session:
        assert session.get(Robot, robot.id).layer == "intersection"
    assert _count(hermes, "state") == 2


async def test_calls_it_cannot_take_get_the_routes_answer(hermes):
    robot = hermes.add_robot("r1")
    await hermes.heartbeat(robot)
    auth = (b"authorization", b"Bearer " + robot.token.encode())
    as_json = (b"content-type", b"application/json")
    state = robot.path("state")
    status, answer = await _asgi_post(hermes.app, state, [b'{"layer": '], [as_json, auth])
    assert status == 422 and answer["error"]["code"] == "malformed_json"
    status, answer = await _asgi_post(
        hermes.app, state, [b'{"layer": "x", "battery": 7, "docked": false}'], [as_json, auth]
    )
    assert status == 422 and answer["error"]["field"] == "battery"
    status, answer = await _asgi_post(
        hermes.app, state, [b'{"layer": "x", "battery": 0.5, "docked": false}'], [as_json]
    )
    assert status == 401 and "Bearer" in answer["error"]["message"]
    status, answer = await _asgi_post(
        hermes.app, robot.path("beacon"), [b'{"beacon": "NOWHERE"}'], [as_json, auth]
    )
    assert status == 422 and answer["error"]["code"] == "unknown_beacon"
    assert _count(hermes, "state") == 1 and _count(hermes, "beacon") == 0  # nothing stored


async def test_a_call_the_lean_path_refuses_is_stored_once_by_the_full_path(hermes):
    robot = hermes.add_robot("r1")
    await hermes.heartbeat(robot)  # offline -> online: the full path
    await hermes.heartbeat(robot)  # the lane
    assert _count(hermes, "state") == 2 and _count(hermes, "robot_online") == 1
    await hermes.submit(pickup="Building 2")  # assigned at once: its state is watched
    await hermes.heartbeat(robot, docked=False)  # full path: it set off for the pickup
    assert _count(hermes, "state") == 3
    assert (await hermes.request_trip(robot))["instruction"] == "start"
