"""Request dependencies: the clock, settings, map view, and who is calling (robot, staff, admin)."""

from __future__ import annotations

from collections.abc import Callable
from datetime import datetime
from typing import Annotated, Any, TypeVar

from fastapi import Depends, Path, Request
from sqlalchemy.orm import Session

from server.db import SessionDep
from server.protocol import BeaconReport
from server.routes.common import RowId
from server.schemas import Principal
from server.services import staff
from server.services.errors import Unauthenticated
from server.services.maps import MapView
from server.services.robot_calls import Call
from server.settings import Settings

SESSION_COOKIE = "hermes_session"
T = TypeVar("T")


async def get_settings(request: Request) -> Settings:
    """The app's settings."""
    return request.app.state.settings


async def get_now(request: Request) -> datetime:
    """The current time from the app's clock (a virtual one in tests and fast simulation)."""
    return request.app.state.clock()


def get_view(request: Request, session: SessionDep) -> MapView:
    """The map in use, as routing sees it."""
    try:
        return request.app.state.map_cache.view(session)
    finally:
        session.commit()  # hold no connection between worker-thread hops


def bearer_token(request: Request) -> str | None:
    """The token of an `Authorization: Bearer ...` header, if there is one."""
    header = request.headers.get("authorization", "")
    scheme, _, token = header.partition(" ")
    return token.strip() or None if scheme.lower() == "bearer" else None


SettingsDep = Annotated[Settings, Depends(get_settings)]
NowDep = Annotated[datetime, Depends(get_now)]
ViewDep = Annotated[MapView, Depends(get_view)]


class RobotCall:
    """One robot's call, handed to the robots' writer: token checked, then the service's rule."""

    def __init__(self, request: Request, robot_id: int, now: datetime) -> None:
        self.app, self.robot_id, self.now = request.app, robot_id, now
        self.token = bearer_token(request)

    async def run(self, action: Callable[..., T], report: Any = None, **kwargs: Any) -> T:
        """Runs `action(session=, robot=, view=, now=, [report=], **kwargs)` for the robot."""
        call = Call(
            action,
            self.now,
            robot_id=self.robot_id,
            token=self.token,
            report=report,
            kwargs=kwargs,
            beacon=isinstance(report, BeaconReport),
        )
        return await self.app.state.robot_writer.run(call)


async def get_robot_call(
    request: Request, now: NowDep, robot_id: Annotated[RowId, Path(description="the robot's id")]
) -> RobotCall:
    """The robot's call: a sign of life, authenticated by the robot's own token."""
    call = RobotCall(request, robot_id, now)
    if call.token is None:
        raise Unauthenticated("a robot call needs `Authorization: Bearer <robot token>`")
    return call


def get_principal(request: Request, session: SessionDep, now: NowDep) -> Principal:
    """The staff member (session cookie) or tool (API key) calling."""
    try:
        principal = _principal(request, session, now)
    finally:
        session.commit()  # hold no connection between worker-thread hops
    if principal is None:
        raise Unauthenticated("sign in, or send `Authorization: Bearer <API key>`")
    return principal


def _principal(request: Request, session: Session, now: datetime) -> Principal | None:
    token = bearer_token(request)
    if token is not None:
        principal = staff.principal_from_key(session=session, key=token)
        if principal is None:
            raise Unauthenticated("unknown API key")
        return principal
    cookie = request.cookies.get(SESSION_COOKIE)
    return staff.principal_from_session(session=session, token=cookie, now=now) if cookie else None


def get_admin(principal: Annotated[Principal, Depends(get_principal)]) -> Principal:
    """The caller, if an administrator."""
    staff.require_admin(principal)
    return principal


RobotCallDep = Annotated[RobotCall, Depends(get_robot_call)]
StaffDep = Annotated[Principal, Depends(get_principal)]
AdminDep = Annotated[Principal, Depends(get_admin)]
