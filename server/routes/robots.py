"""Robot calls (their own token) and the staff's view and creation of robots."""

from __future__ import annotations

from fastapi import APIRouter, Request

from server.db import SessionDep
from server.deps import AdminDep, NowDep, RobotDep, SettingsDep, StaffDep, ViewDep
from server.protocol import (
    BeaconAnswer,
    BeaconReport,
    Ok,
    RobotEventReport,
    StateReport,
    TripAnswer,
    TripRequest,
)
from server.routes.common import ERRORS, sweep_on_read
from server.schemas import RobotCreate, RobotCreated, RobotRead, robot_read
from server.services import robots, trips

router = APIRouter(tags=["robots"], responses=ERRORS)


@router.post("/robots/{robot_id}/request_trip", response_model=TripAnswer)
def request_trip(
    _body: TripRequest,
    robot: RobotDep,
    session: SessionDep,
    view: ViewDep,
    now: NowDep,
    settings: SettingsDep,
):
    """The robot asks for its next leg: `start` with the leg, or `none` with a retry delay."""
    answer = trips.request_trip(session=session, robot=robot, view=view, now=now, settings=settings)
    session.commit()
    return answer


@router.post("/robots/{robot_id}/beacon", response_model=BeaconAnswer)
def beacon(report: BeaconReport, robot: RobotDep, session: SessionDep, view: ViewDep, now: NowDep):
    """The robot's closest beacon changed: the instruction for that intersection."""
    return robots.record_beacon(session=session, robot=robot, report=report, view=view, now=now)


@router.post("/robots/{robot_id}/state", response_model=Ok)
def state(report: StateReport, robot: RobotDep, session: SessionDep, view: ViewDep, now: NowDep):
    """The robot's latest state; also its heartbeat."""
    robots.record_state(session=session, robot=robot, report=report, view=view, now=now)
    return Ok()


@router.post("/robots/{robot_id}/events", response_model=Ok)
def robot_event(
    report: RobotEventReport, robot: RobotDep, session: SessionDep, view: ViewDep, now: NowDep
):
    """Something happened to the robot's body: docked, undocked, bumped, an error."""
    robots.record_event(session=session, robot=robot, report=report, view=view, now=now)
    return Ok()


@router.get("/robots", response_model=list[RobotRead])
def list_robots(request: Request, _who: StaffDep, session: SessionDep, now: NowDep):
    """Every robot with its latest state."""
    sweep_on_read(request, session, now)
    return [robot_read(r) for r in robots.list_all(session=session)]


@router.get("/robots/{robot_id}", response_model=RobotRead)
def get_robot(robot_id: int, request: Request, _who: StaffDep, session: SessionDep, now: NowDep):
    """One robot with its latest state."""
    sweep_on_read(request, session, now)
    return robot_read(robots.get(session=session, robot_id=robot_id))


@router.post("/robots", response_model=RobotCreated, status_code=201)
def create_robot(
    body: RobotCreate, request: Request, _admin: AdminDep, session: SessionDep, now: NowDep
):
    """Creates a robot; its token is in this answer only."""
    view = request.app.state.map_cache.view(session) if body.home else None
    robot, token = robots.create_robot(
        session=session, name=body.name, home=body.home, now=now, view=view
    )
    return RobotCreated(**robot_read(robot).model_dump(), token=token)
