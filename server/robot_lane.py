"""The robots' fast lane: the three calls every robot makes all the time (`state` once a second,
`request_trip` while idle, `beacon` along its route) answered straight from ASGI when the lean
path can answer them, without FastAPI's routing, dependency solving and response validation
(which cost more than the database work of a heartbeat).

It changes no behaviour. A call is taken here only when it is well-formed (a JSON body the
route's own model accepts, a bearer token) and the lean path answers it; a lean path that cannot
answer writes nothing. Everything else (a malformed body, a missing token, an unknown beacon, a
robot that needs the full path, a database failure) goes on to the FastAPI routes with the body
replayed, which answer it exactly as they would have: the same status, the same error body.
The routes stay the contract's one description (OpenAPI) and its full implementation."""

from __future__ import annotations

import json
import re
from typing import Any

from pydantic import ValidationError

from server.protocol import BeaconReport, Ok, StateReport, TripRequest

_PATH = re.compile(r"/api/v1/robots/([0-9]{1,18})/(state|beacon|request_trip)")
_MODELS = {"state": StateReport, "beacon": BeaconReport, "request_trip": TripRequest}
_OK = Ok().model_dump_json().encode()
_MAX_BODY = 64 * 1024  # larger bodies go to the routes (and their limits)


class RobotLane:
    """ASGI middleware in front of the app's routes (see the module's docstring)."""

    def __init__(self, app: Any, owner: Any) -> None:
        self.app, self.owner = app, owner  # the next ASGI app; the FastAPI app (its state)

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        match = _PATH.fullmatch(scope["path"]) if scope["type"] == "http" else None
        if match is None or scope["method"] != "POST":
            return await self.app(scope, receive, send)
        body, more = await _read_body(receive)
        answer = None
        if body is not None:
            try:
                answer = await self._answer(scope, int(match[1]), match[2], body)
            except Exception:  # the routes answer it, with the contract's error body
                answer = None
        if answer is None:
            return await self.app(scope, _replay(more, receive), send)
        headers = [(b"content-type", b"application/json"), (b"content-length", b"%d" % len(answer))]
        await send({"type": "http.response.start", "status": 200, "headers": headers})
        await send({"type": "http.response.body", "body": answer})

    async def _answer(self, scope: dict, robot_id: int, call: str, body: bytes) -> bytes | None:
        """The answer's JSON if the lean path gave one; None sends the call to the routes."""
        token = _bearer(scope)
        if token is None or not _is_json(scope):
            return None
        try:
            report = _MODELS[call].model_validate(json.loads(body))
        except (ValueError, ValidationError):
            return None
        state = self.owner.state
        now = state.clock()
        if call == "state":
            stored = await state.heartbeats.store(robot_id, token, report, now)
            return _OK if stored else None
        if call == "request_trip":
            answer = await state.heartbeats.poll(robot_id, token, now)
            return None if answer is None else answer.model_dump_json().encode()
        answer = await state.beacons.beacon(robot_id, token, report, now)
        return None if answer is None else answer.model_dump_json().encode()


async def _read_body(receive: Any) -> tuple[bytes | None, list[dict]]:
    """The request's body (None if too large or cut off), and the messages read for it."""
    messages, size = [], 0
    while True:
        message = await receive()
        messages.append(message)
        if message["type"] != "http.request":
            return None, messages
        size += len(message.get("body", b""))
        if size > _MAX_BODY:
            return None, messages
        if not message.get("more_body", False):
            return b"".join(m.get("body", b"") for m in messages), messages


def _replay(messages: list[dict], receive: Any) -> Any:
    """A `receive` that gives the messages already read again, then the real ones."""
    pending = list(messages)

    async def replayed() -> dict:
        return pending.pop(0) if pending else await receive()

    return replayed


def _bearer(scope: dict) -> str | None:
    for name, value in scope["headers"]:
        if name == b"authorization":
            scheme, _, token = value.decode("latin-1").partition(" ")
            token = token.strip()
            return token if scheme.lower() == "bearer" and token else None
    return None


def _is_json(scope: dict) -> bool:
    for name, value in scope["headers"]:
        if name == b"content-type":
            return value.split(b";", 1)[0].strip().lower() == b"application/json"
    return False
