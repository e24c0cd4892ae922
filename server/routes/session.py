"""Signing staff in and out of the web pages."""

from __future__ import annotations

import ipaddress

from fastapi import APIRouter, Request, Response
from starlette.concurrency import run_in_threadpool

from server.db import SessionDep
from server.deps import SESSION_COOKIE, NowDep, SettingsDep, StaffDep
from server.routes.common import ERRORS
from server.schemas import Login, Principal
from server.services import staff
from server.settings import Settings

router = APIRouter(tags=["session"], responses=ERRORS)


@router.post("/session", response_model=Principal)
async def sign_in(
    body: Login,
    request: Request,
    response: Response,
    session: SessionDep,
    now: NowDep,
    settings: SettingsDep,
):
    """Checks the password and sets the session cookie (429 with `Retry-After` after too many
    failed attempts on the name or from the address)."""
    address = client_address(request)
    async with request.app.state.sign_in_guard.turn(name=body.name, address=address):
        user, token = await run_in_threadpool(
            guarded_sign_in, request, session, body.name, body.password, now, settings
        )
    set_session_cookie(request, response, token, settings)
    return Principal(kind="user", id=user.id, name=user.name, is_admin=user.is_admin)


def guarded_sign_in(request: Request, session, name: str, password: str, now, settings: Settings):
    """`staff.sign_in` under the attempt limit of the name and the address (for the API's
    sign-in and the pages' alike): the user and the session's secret."""
    with request.app.state.sign_in_guard.attempt(name=name, address=client_address(request)):
        return staff.sign_in(
            session=session, name=name, password=password, now=now, ttl_s=settings.session_ttl_s
        )


def client_address(request: Request) -> str:
    """The address the attempt limit counts by (the proxy's `X-Forwarded-For` if trusted)."""
    return request.client.host if request.client else "unknown"


def set_session_cookie(
    request: Request, response: Response, token: str, settings: Settings
) -> None:
    """Sets the session cookie (for the API's sign-in and the pages' alike)."""
    response.set_cookie(
        SESSION_COOKIE,
        token,
        httponly=True,
        samesite="lax",
        secure=cookie_secure(request, settings),
        max_age=int(settings.session_ttl_s),
    )


def cookie_secure(request: Request, settings: Settings) -> bool:
    """Whether the cookie is `Secure`: as the settings force it, else unless this server
    listens on a loopback address (where a browser may speak plain HTTP to it)."""
    if settings.cookie_secure is not None:
        return settings.cookie_secure
    host = (request.scope.get("server") or ("", 0))[0]
    try:
        return not ipaddress.ip_address(host).is_loopback
    except ValueError:
        return host != "localhost"


@router.get("/session", response_model=Principal)
def whoami(who: StaffDep):
    """Who is signed in (or whose API key this is)."""
    return who


@router.delete("/session", status_code=204)
def sign_out(request: Request, response: Response, session: SessionDep):
    """Ends the session and clears its cookie."""
    token = request.cookies.get(SESSION_COOKIE)
    if token:
        staff.sign_out(session=session, token=token)
    response.delete_cookie(SESSION_COOKIE)
    response.status_code = 204
    return response
