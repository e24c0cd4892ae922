"""One mapping from every failure to the contract's error body: no stack trace reaches a client."""

from __future__ import annotations

import logging
import math

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from sqlalchemy.exc import DBAPIError, InterfaceError, OperationalError
from sqlalchemy.exc import TimeoutError as SQLAlchemyTimeout
from starlette.exceptions import HTTPException as StarletteHTTPException
from starlette.routing import Match

from server.services.errors import DomainError

log = logging.getLogger("hermes.server")


def error_response(status: int, code: str, message: str, field: str | None = None) -> JSONResponse:
    """The contract's error body with its status."""
    detail: dict[str, str] = {"code": code, "message": message}
    if field is not None:
        detail["field"] = field
    return JSONResponse({"error": detail}, status_code=status)


def install(app: FastAPI) -> None:
    """Registers the handlers on the app."""
    app.add_exception_handler(DomainError, _domain)
    app.add_exception_handler(RequestValidationError, _validation)
    app.add_exception_handler(StarletteHTTPException, _http)
    app.add_exception_handler(SQLAlchemyTimeout, _busy)
    app.add_exception_handler(DBAPIError, _database)
    app.add_exception_handler(Exception, _unexpected)


METHODS = ("GET", "HEAD", "POST", "PUT", "PATCH", "DELETE")
RETRY_AFTER_S = "1"  # what a briefly overloaded server asks a client to wait


async def _domain(_request: Request, exc: DomainError) -> JSONResponse:
    response = error_response(exc.status, exc.code, exc.message, exc.field)
    if exc.status in (429, 503):
        wait = getattr(exc, "retry_after_s", None)
        response.headers["Retry-After"] = RETRY_AFTER_S if wait is None else _seconds(wait)
    if exc.status == 401:
        response.headers["WWW-Authenticate"] = "Bearer"
    return response


def _seconds(wait: float) -> str:
    """A `Retry-After` value: whole seconds, at least 1."""
    return str(max(1, math.ceil(wait)))


async def _validation(_request: Request, exc: RequestValidationError) -> JSONResponse:
    first = exc.errors()[0] if exc.errors() else {"loc": (), "msg": "invalid request"}
    loc = [str(part) for part in first.get("loc", ())]
    if first.get("type") == "json_invalid":
        return error_response(
            422, "malformed_json", f"the body is not valid JSON: {first['msg']}", "body"
        )
    field = (
        ".".join(loc[1:]) if len(loc) > 1 and loc[0] in ("body", "query", "path") else ".".join(loc)
    )
    return error_response(
        422, "validation_error", f"{field or 'request'}: {first['msg']}", field or None
    )


async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
    """Starlette's own refusals in the contract's body; its 400 is a body it could not decode
    (invalid UTF-8, nesting too deep), which is malformed JSON like any other."""
    if exc.status_code == 400:
        return error_response(
            422, "malformed_json", "the body is not valid JSON (encoding or nesting)", "body"
        )
    codes = {404: "not_found", 405: "method_not_allowed", 401: "unauthenticated"}
    response = error_response(
        exc.status_code, codes.get(exc.status_code, "http_error"), str(exc.detail)
    )
    response.headers.update(exc.headers or {})
    if exc.status_code == 405:
        response.headers["Allow"] = ", ".join(_allowed(request))
    return response


def _allowed(request: Request) -> list[str]:
    """The methods some route takes at the request's path (Starlette names only the first's)."""
    routes = request.app.router.routes
    return [
        method
        for method in METHODS
        if any(r.matches({**request.scope, "method": method})[0] == Match.FULL for r in routes)
    ]


async def _database(request: Request, exc: DBAPIError) -> JSONResponse:
    """A database that is busy, restarting or unreachable is the server briefly overloaded
    (503); any other database error is the server's own failure."""
    if isinstance(exc, OperationalError | InterfaceError) or exc.connection_invalidated:
        return await _busy(request, exc)
    return await _unexpected(request, exc)


async def _busy(_request: Request, exc: Exception) -> JSONResponse:
    log.warning("database busy or unavailable: %s", exc)
    response = error_response(503, "database_busy", "the database is busy; retry shortly")
    response.headers["Retry-After"] = RETRY_AFTER_S
    return response


async def _unexpected(_request: Request, exc: Exception) -> JSONResponse:
    log.exception("unexpected error", exc_info=exc)
    return error_response(500, "internal_error", "the server failed; the error has been logged")
