"""Request dependencies: the clock, settings, map view, and who is calling (robot, staff, admin)."""

from __future__ import annotations

from collections.abc import Callable
from datetime import datetime
from typing import Annotated, Any, TypeVar

from fastapi import Depends, Path, Request
from sqlalchemy.orm import Session
from starlette.concurrency import run_in_threadpool

from server.db import SessionDep
from server.protocol import BeaconAnswer, BeaconReport, StateReport, TripNone, TripStart
from server.schemas import Principal
from server.services import robots, staff, trips
from server.services.errors import Unauthenticated
from server.services.maps import MapView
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
        session.commit()  # hold no connection between worker-thread hops (see `release`)


def bearer_token(request: Request) -> str | None:
    """The token of an `Authorization: Bearer ...` header, if there is one."""
    header = request.headers.get("authorization", "")
    scheme, _, token = header.partition(" ")
    return token.strip() or None if scheme.lower() == "bearer" else None


SettingsDep = Annotated[Settings, Depends(get_settings)]
NowDep = Annotated[datetime, Depends(get_now)]
ViewDep = Annotated[MapView, Depends(get_view)]


class RobotCall:
    """One robot's call, run on a worker thread in one session: token checked, then the action."""

    def __init__(self, request: Request, robot_id: int, now: datetime) -> None:
        self.app, self.robot_id, self.now = request.app, robot_id, now
        self.token = bearer_token(request)

    async def run(self, action: Callable[..., T], **kwargs: Any) -> T:
        """Runs `action(session=, robot=, view=, now=, **kwargs)` for the authenticated robot."""
        async with self.app.state.db_slots:  # queue here, not as threads blocked on the pool
            return await run_in_threadpool(self._run, action, kwargs)

    async def request_trip(self, settings: Settings) -> TripStart | TripNone:
        """The next leg: the lean path when it can, else the full one."""
        answer = await self.app.state.heartbeats.poll(self.robot_id, self.token, self.now)
        return answer or await self.run(trips.request_trip, settings=settings)

    async def beacon(self, report: BeaconReport) -> BeaconAnswer:
        """The instruction at a beacon: the lean path when it can, else the full one."""
        answer = await self.app.state.beacons.beacon(self.robot_id, self.token, report, self.now)
        if answer is None:
            answer = await self.run(robots.record_beacon, report=report)
        return answer

    async def heartbeat(self, report: StateReport) -> None:
        """Stores a state report: the lean path when it can, else the full one."""
        writer = self.app.state.heartbeats
        if not await writer.store(self.robot_id, self.token, report, self.now):
            await self.run(robots.record_state, report=report)

    def _run(self, action: Callable[..., T], kwargs: dict[str, Any]) -> T:
        with self.app.state.session_factory() as session:
            robot = robots.authenticate(session=session, robot_id=self.robot_id, token=self.token)
            robots.touch(session=session, robot=robot, now=self.now)
            view = self.app.state.map_cache.view(session)
            return action(session=session, robot=robot, view=view, now=self.now, **kwargs)


async def get_robot_call(
    request: Request, now: NowDep, robot_id: Annotated[int, Path(description="the robot's id")]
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
