"""Request dependencies: the clock, settings, map view, and who is calling (robot, staff, admin)."""

from __future__ import annotations

from datetime import datetime
from typing import Annotated

from fastapi import Depends, Path, Request

from server.db import SessionDep
from server.models import Robot
from server.schemas import Principal
from server.services import robots, staff
from server.services.errors import Unauthenticated
from server.services.maps import MapView
from server.settings import Settings

SESSION_COOKIE = "hermes_session"


def get_settings(request: Request) -> Settings:
    """The app's settings."""
    return request.app.state.settings


def get_now(request: Request) -> datetime:
    """The current time from the app's clock (a virtual one in tests and fast simulation)."""
    return request.app.state.clock()


def get_view(request: Request, session: SessionDep) -> MapView:
    """The map in use, as routing sees it."""
    return request.app.state.map_cache.view(session)


def bearer_token(request: Request) -> str | None:
    """The token of an `Authorization: Bearer ...` header, if there is one."""
    header = request.headers.get("authorization", "")
    scheme, _, token = header.partition(" ")
    return token.strip() or None if scheme.lower() == "bearer" else None


SettingsDep = Annotated[Settings, Depends(get_settings)]
NowDep = Annotated[datetime, Depends(get_now)]
ViewDep = Annotated[MapView, Depends(get_view)]


def get_robot(
    request: Request,
    session: SessionDep,
    now: NowDep,
    robot_id: Annotated[int, Path(description="the robot's id")],
) -> Robot:
    """The robot whose path this is, authenticated by its own token; a call is a sign of life."""
    robot = robots.authenticate(session=session, robot_id=robot_id, token=bearer_token(request))
    robots.touch(session=session, robot=robot, now=now)
    return robot


def get_principal(request: Request, session: SessionDep, now: NowDep) -> Principal:
    """The staff member (session cookie) or tool (API key) calling."""
    token = bearer_token(request)
    if token is not None:
        principal = staff.principal_from_key(session=session, key=token)
        if principal is None:
            raise Unauthenticated("unknown API key")
        return principal
    cookie = request.cookies.get(SESSION_COOKIE)
    principal = (
        staff.principal_from_session(session=session, token=cookie, now=now) if cookie else None
    )
    if principal is None:
        raise Unauthenticated("sign in, or send `Authorization: Bearer <API key>`")
    return principal


def get_admin(principal: Annotated[Principal, Depends(get_principal)]) -> Principal:
    """The caller, if an administrator."""
    staff.require_admin(principal)
    return principal


RobotDep = Annotated[Robot, Depends(get_robot)]
StaffDep = Annotated[Principal, Depends(get_principal)]
AdminDep = Annotated[Principal, Depends(get_admin)]
