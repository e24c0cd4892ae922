"""The OpenAPI document as the contract says: every status a path can answer with the error body,
and who may call it (a robot's token, an API key, the session cookie)."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi

ERROR_REF = {"$ref": "#/components/schemas/ErrorBody"}
# what any operation may answer, before or beside its route (limits, overload, the unexpected)
EVERY_CALL = {
    "400": "not valid HTTP/1.1 (answered before the app; the connection is closed)",
    "401": "no credentials, or credentials nobody issued (`WWW-Authenticate: Bearer`)",
    "408": "the request's head or its body did not arrive within the read timeout",
    "413": "the body is larger than the limit",
    "414": "the URL is longer than the limit",
    "422": "a value, field or body the contract does not allow (the field is named)",
    "431": "the headers are larger than the limit",
    "500": "the server failed (logged; never a stack trace)",
    "503": "the server is briefly overloaded (`Retry-After`)",
}
SIGN_IN = {"429": "too many failed sign-ins, or one being checked (`Retry-After`)"}
SECURITY_SCHEMES = {
    "robotToken": {"type": "http", "scheme": "bearer", "description": "a robot's own token"},
    "apiKey": {"type": "http", "scheme": "bearer", "description": "an API key (tools)"},
    "session": {
        "type": "apiKey",
        "in": "cookie",
        "name": "hermes_session",
        "description": "the session cookie set by `POST /api/v1/session`",
    },  # fmt: skip
}
OPEN = {("post", "/api/v1/session"), ("delete", "/api/v1/session")}


def install(app: FastAPI) -> None:
    """Makes the app's `/openapi.json` the complete contract."""
    app.openapi = lambda: app.openapi_schema or _build(app)


def _build(app: FastAPI) -> dict[str, Any]:
    schema = get_openapi(title=app.title, version=app.version, description=app.description,
                         routes=app.routes)  # fmt: skip
    schema.setdefault("components", {})["securitySchemes"] = SECURITY_SCHEMES
    for path, operations in schema["paths"].items():
        for method, operation in operations.items():
            _complete(operation, method, path)
    app.openapi_schema = schema
    return schema


def _complete(operation: dict[str, Any], method: str, path: str) -> None:
    """Adds the statuses every call may answer, and the operation's security."""
    responses = operation.setdefault("responses", {})
    statuses = {**EVERY_CALL, **(SIGN_IN if (method, path) == ("post", "/api/v1/session") else {})}
    if (method, path) in OPEN:
        statuses.pop("401")
    for status, description in statuses.items():
        answer = responses.setdefault(status, {"description": description})
        answer["content"] = {"application/json": {"schema": ERROR_REF}}
    operation["security"] = _security(method, path)


def _security(method: str, path: str) -> list[dict[str, list]]:
    if (method, path) in OPEN:
        return []
    if path.startswith("/api/v1/robots/{robot_id}/") and method == "post":
        return [{"robotToken": []}]
    return [{"apiKey": []}, {"session": []}]
