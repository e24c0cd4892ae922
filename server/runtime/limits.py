"""What a request may cost the server before any route sees it: its headers and URL bounded, a
call that needs credentials and has none refused before its body is read, and the body read
within a size and a time limit (so a stalled or huge upload holds neither memory nor a worker)."""

from __future__ import annotations

import asyncio
from dataclasses import dataclass
from typing import Any

from server.errors import error_response

API = "/api/v1/"
OPEN_CALLS = {("POST", "/api/v1/session"), ("DELETE", "/api/v1/session")}
SESSION_COOKIE = b"hermes_session="


@dataclass(frozen=True)
class Limits:
    """The bounds of one request."""

    body_bytes: int = 64 * 1024
    header_bytes: int = 16 * 1024
    url_bytes: int = 8 * 1024
    read_timeout_s: float = 10.0


class Refused(Exception):
    """A request answered before the app: the status, code and message of its error body."""

    def __init__(self, status: int, code: str, message: str, **headers: str) -> None:
        super().__init__(message)
        self.status, self.code, self.message, self.headers = status, code, message, headers


class RequestLimits:
    """ASGI middleware enforcing `Limits` on every HTTP request."""

    def __init__(self, app: Any, limits: Limits | None = None) -> None:
        self.app, self.limits = app, limits or Limits()

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        try:
            check_head(scope, self.limits)
            body = await read_body(receive, self.limits)
        except Refused as refused:
            return await _answer(refused, scope, receive, send)
        await self.app(scope, _replay(body, receive), send)


def check_head(scope: dict, limits: Limits) -> None:
    """Refuses an oversized URL or header block, a body announced too large, and a call that
    needs credentials and carries none (before a byte of its body is read)."""
    url = len(scope.get("raw_path") or b"") + len(scope.get("query_string") or b"")
    if url > limits.url_bytes:
        raise url_too_long(limits)
    headers = scope["headers"]
    if header_block_bytes(headers) > limits.header_bytes:
        raise headers_too_large(limits)
    length = _header(headers, b"content-length")
    if length is not None and (not length.isdigit() or int(length) > limits.body_bytes):
        raise _too_large(limits)
    if _needs_credentials(scope) and not _has_credentials(headers):
        raise Refused(401, "unauthenticated", "send `Authorization: Bearer <key or token>`, "
                      "or sign in", **{"WWW-Authenticate": "Bearer"})  # fmt: skip


async def read_body(receive: Any, limits: Limits) -> bytes:
    """The whole body, refused once it passes the limit or stalls past the read timeout."""
    chunks, size, more = [], 0, True
    while more:
        try:
            message = await asyncio.wait_for(receive(), limits.read_timeout_s)
        except TimeoutError:
            raise too_slow("body") from None
        if message["type"] != "http.request":
            raise Refused(400, "disconnected", "the client went away")
        chunk, more = message.get("body", b""), message.get("more_body", False)
        size += len(chunk)
        if size > limits.body_bytes:
            raise _too_large(limits)
        chunks.append(chunk)
    return b"".join(chunks)


def header_block_bytes(headers: list) -> int:
    """The size of the header block as sent: each `name: value` line and the blank line."""
    return sum(len(name) + len(value) + 4 for name, value in headers) + 2


def url_too_long(limits: Limits) -> Refused:
    return Refused(414, "uri_too_long", f"the URL is longer than {limits.url_bytes} bytes")


def headers_too_large(limits: Limits) -> Refused:
    message = f"the headers are longer than {limits.header_bytes} bytes"
    return Refused(431, "headers_too_large", message)


def too_slow(what: str) -> Refused:
    return Refused(408, "request_timeout", f"the {what} did not arrive in time")


def _too_large(limits: Limits) -> Refused:
    return Refused(413, "body_too_large", f"the body is larger than {limits.body_bytes} bytes")


def _needs_credentials(scope: dict) -> bool:
    """Whether the call carries a body to a path that always needs a key, token or session."""
    method, path = scope["method"], scope["path"]
    return (
        method in ("POST", "PUT", "PATCH")
        and path.startswith(API)
        and ((method, path) not in OPEN_CALLS)
    )


def _has_credentials(headers: list) -> bool:
    if _header(headers, b"authorization"):
        return True
    return any(SESSION_COOKIE in value for name, value in headers if name == b"cookie")


def _header(headers: list, name: bytes) -> str | None:
    for key, value in headers:
        if key == name:
            return value.decode("latin-1").strip()
    return None


def _replay(body: bytes, receive: Any) -> Any:
    """A `receive` that gives the body read already, then the client's next messages."""
    sent = False

    async def replayed() -> dict:
        nonlocal sent
        if sent:
            return await receive()
        sent = True
        return {"type": "http.request", "body": body, "more_body": False}

    return replayed


async def _answer(refused: Refused, scope: dict, receive: Any, send: Any) -> None:
    response = error_response(refused.status, refused.code, refused.message)
    response.headers.update(refused.headers)
    if refused.status in (408, 413, 431, 414):
        response.headers["Connection"] = "close"
    await response(scope, receive, send)
