"""Robots: creating them, checking their tokens, and what they report (state, beacons, events).

A robot's call runs in a batch (`robot_calls.py`): `robot` is its row, locked, and the rules
change it in memory; the batch stores every robot it heard from in one statement."""

from __future__ import annotations

import hmac
from datetime import datetime
from typing import TYPE_CHECKING

from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from server.domain.robot import BeaconStep, after_event, after_state, at_beacon, moved
from server.domain.trip import current_leg
from server.models import Robot
from server.protocol import BeaconAnswer, BeaconReport, RobotEventReport, StateReport
from server.schemas import robot_row_message
from server.services import events, trips
from server.services.errors import Conflict, Forbidden, NotFound, Unauthenticated
from server.services.maps import MapView
from server.services.staff import hash_token, new_secret
from server.services.status import publish_robot
from server.store import robots as store
from server.store import trips as trip_rows
from server.store.robots import Row

if TYPE_CHECKING:
    from server.services.robot_calls import Batch


def create_robot(
    *, session: Session, name: str, home: str | None, now: datetime, view: MapView | None = None
) -> tuple[Robot, str]:
    """Creates a robot (docked at `home`, if given); returns it and its token, shown once."""
    if home is not None and view is not None:
        view.check_node(home, "home")
    token = new_secret("hr")
    robot = Robot(name=name, token_hash=hash_token(token), created_at=now, home=home,
                  last_beacon=home, docked=home is not None, online=False)  # fmt: skip
    try:
        store.add(session, robot)
    except IntegrityError as exc:
        session.rollback()
        raise Conflict(
            f"a robot called {name!r} already exists", field="name", code="duplicate"
        ) from exc
    events.log(session, at=now, source="staff", kind="robot_created", robot_id=robot.id,
               data={"name": name, "home": home})  # fmt: skip
    publish_robot(session, robot)
    session.commit()
    return robot, token


def authenticate(*, robot: Row | None, robot_id: int, token: str | None) -> Row:
    """The robot whose path this is, if the token is its own (401 without one, 403 otherwise)."""
    if not token:
        raise Unauthenticated("a robot call needs `Authorization: Bearer <robot token>`")
    if robot is None or not hmac.compare_digest(robot["token_hash"], hash_token(token)):
        raise Forbidden(f"this token does not belong to robot {robot_id}")
    return robot


def check_report(report: object, view: MapView) -> None:
    """Refuses a report naming a beacon the map does not have (before anything is stored)."""
    for field in ("beacon", "last_beacon", "node"):
        node = getattr(report, field, None)
        if node is not None:
            view.check_node(node, field)


def touch(*, batch: Batch, robot: Row, now: datetime) -> None:
    """Records a sign of life; a robot that was offline is back, and idle."""
    robot["last_seen_at"] = now
    if not robot["online"]:
        robot["online"] = True
        events.log(batch.session, at=now, source="server", kind="robot_online",
                   robot_id=robot["id"])  # fmt: skip


def record_state(*, batch: Batch, robot: Row, report: StateReport, now: datetime) -> None:
    """Stores a state report (the heartbeat) on the robot's row and in the log."""
    if report.last_beacon is not None:
        robot["last_beacon"], robot["previous_beacon"] = moved(
            robot["last_beacon"], robot["previous_beacon"], report.last_beacon
        )
    robot.update(layer=report.layer, battery=report.battery, docked=report.docked)
    pose = report.pose
    x, y, yaw = (pose.x, pose.y, pose.yaw) if pose else (None, None, None)
    robot.update(pose_x=x, pose_y=y, pose_yaw=yaw)
    _log_report(batch, robot, "state", report, now)
    trip = batch.trip_of(robot)
    leg = current_leg(trip) if trip else None
    step = after_state(leg, docked=report.docked, last_beacon=robot["last_beacon"])
    trips.take_step(batch=batch, robot=robot, step=step, now=now)
    _publish(batch, robot)


def record_beacon(*, batch: Batch, robot: Row, report: BeaconReport, now: datetime) -> BeaconAnswer:
    """Stores the robot's new closest beacon and answers the instruction for that intersection."""
    beacon = report.beacon
    robot["last_beacon"], robot["previous_beacon"] = moved(
        robot["last_beacon"], robot["previous_beacon"], beacon
    )
    robot["docked"] = False
    _log_report(batch, robot, "beacon", report, now)
    trip = batch.trip_of(robot)
    leg = current_leg(trip) if trip else None
    step = at_beacon(batch.view.topology, leg, beacon=beacon, previous=robot["previous_beacon"])
    trip_ref = str(trip.id) if trip else None
    if step.failure is not None:
        trips.change(batch, robot, lambda change: change.fail(step.failure), now)
        trip_ref = None
    elif leg is not None and step.route is not None:
        _follow(batch, robot, leg, step, now)
    answer = BeaconAnswer(
        instruction=step.instruction, node=beacon, next=step.next, trip_id=trip_ref
    )
    events.log(batch.session, at=now, source="server", kind="instruction", robot_id=robot["id"],
               trip_id=robot["trip_id"], data=answer.model_dump(mode="json"))  # fmt: skip
    _publish(batch, robot)
    return answer


def _follow(batch: Batch, robot: Row, leg, step: BeaconStep, now: datetime) -> None:
    """The robot drives its leg: a pickup under way, the route re-planned, the leg docking."""
    if leg.kind == "pickup":
        trips.take_step(batch=batch, robot=robot, step="mark_moving", now=now)
    route, status = leg.route, leg.status
    if step.route != leg.route:
        events.log(batch.session, at=now, source="server", kind="replanned",
                   robot_id=robot["id"], trip_id=leg.trip_id,
                   data={"from": robot["last_beacon"], "route": step.route})  # fmt: skip
        leg.route = step.route
    if step.docking:
        leg.status = "docking"
    if (route, status) != (leg.route, leg.status):
        trip_rows.write_legs(batch.connection, [leg])


def record_event(*, batch: Batch, robot: Row, report: RobotEventReport, now: datetime) -> None:
    """Logs a body event; `docked` at the leg's destination ends the leg's drive."""
    _log_report(batch, robot, f"robot_{report.type}", report, now)
    if report.type in ("docked", "undocked"):
        robot["docked"] = report.type == "docked"
    trip = batch.trip_of(robot)
    leg = current_leg(trip) if trip else None
    step = after_event(leg, report.type, report.node or robot["last_beacon"])
    trips.take_step(batch=batch, robot=robot, step=step, now=now)
    _publish(batch, robot)


def _log_report(batch: Batch, robot: Row, kind: str, report, now: datetime) -> None:
    """The robot's report in the event log, as it was sent."""
    events.log(batch.session, at=now, source="robot", kind=kind, robot_id=robot["id"],
               trip_id=robot["trip_id"], data=report.model_dump(mode="json"))  # fmt: skip


def _publish(batch: Batch, robot: Row) -> None:
    """Queues the robot's new state for the stream."""
    events.publish(batch.session, "robot", robot_row_message(robot))


def get(*, session: Session, robot_id: int) -> Robot:
    """One robot, or NotFound."""
    robot = store.get(session, robot_id)
    if robot is None:
        raise NotFound(f"no robot {robot_id}", field="robot_id")
    return robot


def list_all(*, session: Session) -> list[Robot]:
    """Every robot, by id."""
    return store.all_robots(session)
