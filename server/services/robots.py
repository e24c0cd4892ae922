"""Robots: creating them, checking their tokens, and what they report (state, beacons, events)."""

from __future__ import annotations

import hmac
from datetime import datetime

from sqlalchemy import select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from server.domain.robot import BeaconStep, after_event, after_state, at_beacon, moved
from server.domain.trip import current_leg
from server.models import Delivery, Robot
from server.protocol import BeaconAnswer, BeaconReport, RobotEventReport, StateReport
from server.services import events, trips
from server.services.errors import Conflict, Forbidden, NotFound, Unauthenticated
from server.services.maps import MapView
from server.services.staff import hash_token, new_secret
from server.services.status import publish_robot, set_delivery_status


def create_robot(
    *, session: Session, name: str, home: str | None, now: datetime, view: MapView | None = None
) -> tuple[Robot, str]:
    """Creates a robot (docked at `home`, if given); returns it and its token, shown once."""
    if home is not None and view is not None:
        view.check_node(home, "home")
    token = new_secret("hr")
    robot = Robot(
        name=name,
        token_hash=hash_token(token),
        created_at=now,
        home=home,
        last_beacon=home,
        docked=home is not None,
        online=False,
    )
    session.add(robot)
    try:
        session.flush()
    except IntegrityError as exc:
        session.rollback()
        raise Conflict(
            f"a robot called {name!r} already exists", field="name", code="duplicate"
        ) from exc
    events.log(
        session,
        at=now,
        source="staff",
        kind="robot_created",
        robot_id=robot.id,
        data={"name": name, "home": home},
    )
    publish_robot(session, robot)
    session.commit()
    return robot, token


def authenticate(*, robot: Robot | None, robot_id: int, token: str | None) -> Robot:
    """The robot whose path this is, if the token is its own (401 without one, 403 otherwise)."""
    if not token:
        raise Unauthenticated("a robot call needs `Authorization: Bearer <robot token>`")
    if robot is None or not hmac.compare_digest(robot.token_hash, hash_token(token)):
        raise Forbidden(f"this token does not belong to robot {robot_id}")
    return robot


def check_report(report: object, view: MapView) -> None:
    """Refuses a report naming a beacon the map does not have (before anything is stored)."""
    for field in ("beacon", "last_beacon", "node"):
        node = getattr(report, field, None)
        if node is not None:
            view.check_node(node, field)


def touch(*, session: Session, robot: Robot, now: datetime) -> None:
    """Records a sign of life; a robot that was offline is back, and idle."""
    robot.last_seen_at = now
    if not robot.online:
        robot.online = True
        events.log(session, at=now, source="server", kind="robot_online", robot_id=robot.id)


def record_state(
    *, session: Session, robot: Robot, report: StateReport, view: MapView, now: datetime
) -> None:
    """Stores a state report (the heartbeat) on the robot's row and in the log."""
    if report.last_beacon is not None:
        robot.last_beacon, robot.previous_beacon = moved(
            robot.last_beacon, robot.previous_beacon, report.last_beacon
        )
    robot.layer, robot.battery, robot.docked = report.layer, report.battery, report.docked
    pose = report.pose
    robot.pose_x, robot.pose_y, robot.pose_yaw = (pose.x, pose.y, pose.yaw) if pose else (None,) * 3
    _log_report(session, robot, "state", report, now)
    trip = trips.current_trip(session, robot)
    leg = current_leg(trip) if trip else None
    step = after_state(leg, docked=report.docked, last_beacon=robot.last_beacon)
    trips.take_step(session=session, trip=trip, step=step, now=now)
    publish_robot(session, robot)


def record_beacon(
    *, session: Session, robot: Robot, report: BeaconReport, view: MapView, now: datetime
) -> BeaconAnswer:
    """Stores the robot's new closest beacon and answers the instruction for that intersection."""
    beacon = report.beacon
    robot.last_beacon, robot.previous_beacon = moved(
        robot.last_beacon, robot.previous_beacon, beacon
    )
    robot.docked = False
    _log_report(session, robot, "beacon", report, now)
    trip = trips.current_trip(session, robot)
    leg = current_leg(trip) if trip else None
    step = at_beacon(view.topology, leg, beacon=beacon, previous=robot.previous_beacon)
    trip_ref = str(trip.id) if trip else None
    if step.failure is not None:
        _fail(session, trip, step.failure, now)
        trip_ref = None
    elif leg is not None and step.route is not None:
        _follow(session, robot, trip, leg, step, now)
    answer = BeaconAnswer(
        instruction=step.instruction, node=beacon, next=step.next, trip_id=trip_ref
    )
    events.log(
        session,
        at=now,
        source="server",
        kind="instruction",
        robot_id=robot.id,
        trip_id=robot.trip_id,
        data=answer.model_dump(mode="json"),
    )
    publish_robot(session, robot)
    return answer


def _follow(session: Session, robot: Robot, trip, leg, step: BeaconStep, now: datetime) -> None:
    """The robot drives its leg: a pickup under way, the route re-planned, the leg docking."""
    if leg.kind == "pickup":
        trips.mark_moving(session=session, trip=trip, now=now)
    if step.route != leg.route:
        events.log(
            session,
            at=now,
            source="server",
            kind="replanned",
            robot_id=robot.id,
            trip_id=trip.id,
            data={"from": robot.last_beacon, "route": step.route},
        )
        leg.route = step.route
    if step.docking:
        leg.status = "docking"


def record_event(
    *, session: Session, robot: Robot, report: RobotEventReport, view: MapView, now: datetime
) -> None:
    """Logs a body event; `docked` at the leg's destination ends the leg's drive."""
    _log_report(session, robot, f"robot_{report.type}", report, now)
    if report.type in ("docked", "undocked"):
        robot.docked = report.type == "docked"
    trip = trips.current_trip(session, robot)
    leg = current_leg(trip) if trip else None
    step = after_event(leg, report.type, report.node or robot.last_beacon)
    trips.take_step(session=session, trip=trip, step=step, now=now)
    publish_robot(session, robot)


def _log_report(session: Session, robot: Robot, kind: str, report, now: datetime) -> None:
    """The robot's report in the event log, as it was sent."""
    events.log(
        session,
        at=now,
        source="robot",
        kind=kind,
        robot_id=robot.id,
        trip_id=robot.trip_id,
        data=report.model_dump(mode="json"),
    )


def get(*, session: Session, robot_id: int) -> Robot:
    """One robot, or NotFound."""
    robot = session.get(Robot, robot_id)
    if robot is None:
        raise NotFound(f"no robot {robot_id}", field="robot_id")
    return robot


def list_all(*, session: Session) -> list[Robot]:
    """Every robot, by id."""
    return list(session.scalars(select(Robot).order_by(Robot.id)))


def _fail(session: Session, trip, reason: str, now: datetime) -> None:
    """A leg that can no longer be driven: the trip is aborted and the delivery fails."""
    trips.abort(session=session, trip=trip, now=now, reason=reason)
    if trip.delivery_id is not None:  # a repositioning trip carries none
        delivery = session.get(Delivery, trip.delivery_id)
        set_delivery_status(session, delivery, "failed", now=now, reason=reason)
