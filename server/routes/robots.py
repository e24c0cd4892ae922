"""Robot calls (their own token) and the staff's view and creation of robots."""

from __future__ import annotations

from fastapi import APIRouter, Request

from server.db import SessionDep
from server.deps import AdminDep, NowDep, RobotCallDep, SettingsDep, StaffDep
from server.protocol import (
    BeaconAnswer,
    BeaconReport,
    Ok,
    RobotEventReport,
    StateReport,
    TripAnswer,
    TripRequest,
)
from server.routes.common import ERRORS, RowId
from server.schemas import RobotCreate, RobotCreated, RobotRead, robot_read
from server.services import robots, trips

router = APIRouter(tags=["robots"], responses=ERRORS)


@router.post(
    "/robots/{robot_id}/request_trip", response_model=TripAnswer, response_model_exclude_none=True
)
async def request_trip(_body: TripRequest, call: RobotCallDep, settings: SettingsDep):
    """The robot asks for its next leg: `start` with the leg, or `none` with a retry delay
    (and `wait`, naming the held dock, when the next leg waits for its dock)."""
    return await call.run(trips.request_trip, settings=settings)


@router.post("/robots/{robot_id}/beacon", response_model=BeaconAnswer)
async def beacon(report: BeaconReport, call: RobotCallDep):
    """The robot's closest beacon changed: the instruction for that intersection."""
    return await call.run(robots.record_beacon, report)


@router.post("/robots/{robot_id}/state", response_model=Ok)
async def state(report: StateReport, call: RobotCallDep):
    """The robot's latest state; also its heartbeat."""
    await call.run(robots.record_state, report)
    return Ok()


@router.post("/robots/{robot_id}/events", response_model=Ok)
async def robot_event(report: RobotEventReport, call: RobotCallDep):
    """Something happened to the robot's body: docked, undocked, bumped, an error."""
    await call.run(robots.record_event, report)
    return Ok()


@router.get("/robots", response_model=list[RobotRead])
def list_robots(_who: StaffDep, session: SessionDep):
    """Every robot with its latest state."""
    return [robot_read(r) for r in robots.list_all(session=session)]


@router.get("/robots/{robot_id}", response_model=RobotRead)
def get_robot(robot_id: RowId, _who: StaffDep, session: SessionDep):
    """One robot with its latest state."""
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
