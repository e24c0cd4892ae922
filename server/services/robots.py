"""Robots: creating them, checking their tokens, and what they report (state, beacons, events)."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import select
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session

from server.models import Delivery, Robot
from server.navigation import NoRoute, decide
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


def authenticate(*, session: Session, robot_id: int, token: str | None) -> Robot:
    """The robot whose path this is, if the token is its own (401 without one, 403 otherwise)."""
    if not token:
        raise Unauthenticated("a robot call needs `Authorization: Bearer <robot token>`")
    robot = session.scalars(select(Robot).where(Robot.token_hash == hash_token(token))).first()
    if robot is None or robot.id != robot_id:
        raise Forbidden(f"this token does not belong to robot {robot_id}")
    return robot


def touch(*, session: Session, robot: Robot, now: datetime) -> None:
    """Records a sign of life; a robot that was offline is back, and idle."""
    robot.last_seen_at = now
    if not robot.online:
        robot.online = True
        events.log(session, at=now, source="server", kind="robot_online", robot_id=robot.id)
        session.flush()  # stored before the call reads the row again (`request_trip` locks it)


def record_state(
    *, session: Session, robot: Robot, report: StateReport, view: MapView, now: datetime
) -> None:
    """Stores a state report (the heartbeat) on the robot's row and in the log."""
    if report.last_beacon is not None:
        view.check_node(report.last_beacon, "last_beacon")
        _move_to(robot, report.last_beacon)
    robot.layer, robot.battery, robot.docked = report.layer, report.battery, report.docked
    pose = report.pose
    robot.pose_x, robot.pose_y, robot.pose_yaw = (pose.x, pose.y, pose.yaw) if pose else (None,) * 3
    events.log(
        session,
        at=now,
        source="robot",
        kind="state",
        robot_id=robot.id,
        trip_id=robot.trip_id,
        data=report.model_dump(mode="json"),
    )
    trip = trips.current_trip(session, robot)
    leg = trips.current_leg(trip) if trip else None
    if leg is not None and leg.kind == "pickup" and not report.docked and leg.status == "active":
        trips.mark_moving(session=session, trip=trip, now=now)
    if (
        leg is not None
        and leg.status == "docking"
        and report.docked
        and robot.last_beacon == leg.to_node
    ):
        trips.arrive(session=session, trip=trip, now=now)
    publish_robot(session, robot)
    session.commit()


def record_beacon(
    *, session: Session, robot: Robot, report: BeaconReport, view: MapView, now: datetime
) -> BeaconAnswer:
    """Stores the robot's new closest beacon and answers the instruction for that intersection."""
    beacon = view.check_node(report.beacon, "beacon")
    previous = robot.last_beacon if robot.last_beacon != beacon else robot.previous_beacon
    _move_to(robot, beacon)
    robot.docked = False
    events.log(
        session,
        at=now,
        source="robot",
        kind="beacon",
        robot_id=robot.id,
        trip_id=robot.trip_id,
        data=report.model_dump(mode="json"),
    )
    answer = _instruct(session, robot, beacon, previous, view, now)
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
    session.commit()
    return answer


def _instruct(
    session: Session, robot: Robot, beacon: str, previous: str | None, view: MapView, now: datetime
) -> BeaconAnswer:
    """The instruction at `beacon` for the robot's leg under way (`none` without one)."""
    trip = trips.current_trip(session, robot)
    leg = trips.current_leg(trip) if trip else None
    trip_ref = str(trip.id) if trip else None
    if leg is None or leg.status not in trips.UNDER_WAY:
        return BeaconAnswer(instruction="none", node=beacon, next=None, trip_id=trip_ref)
    if leg.kind == "pickup":
        trips.mark_moving(session=session, trip=trip, now=now)
    try:
        decision = decide(
            view.topology, beacon=beacon, previous=previous, goal=leg.to_node, route=leg.route
        )
    except NoRoute as exc:
        _fail(session, trip, str(exc), now)
        return BeaconAnswer(instruction="none", node=beacon, next=None, trip_id=None)
    if decision.route != leg.route:
        events.log(
            session,
            at=now,
            source="server",
            kind="replanned",
            robot_id=robot.id,
            trip_id=trip.id,
            data={"from": beacon, "route": decision.route},
        )
        leg.route = decision.route
    if decision.instruction == "dock":
        leg.status, robot.watch_state = "docking", True
    return BeaconAnswer(
        instruction=decision.instruction, node=beacon, next=decision.next, trip_id=trip_ref
    )


def record_event(
    *, session: Session, robot: Robot, report: RobotEventReport, view: MapView, now: datetime
) -> None:
    """Logs a body event; `docked` at the leg's destination ends the leg's drive."""
    if report.node is not None:
        view.check_node(report.node, "node")
    events.log(
        session,
        at=now,
        source="robot",
        kind=f"robot_{report.type}",
        robot_id=robot.id,
        trip_id=robot.trip_id,
        data=report.model_dump(mode="json"),
    )
    trip = trips.current_trip(session, robot)
    leg = trips.current_leg(trip) if trip else None
    if report.type in ("docked", "undocked"):
        robot.docked = report.type == "docked"
    if leg is not None and report.type == "undocked" and leg.kind == "pickup":
        trips.mark_moving(session=session, trip=trip, now=now)
    if (
        leg is not None
        and report.type == "docked"
        and leg.status in trips.UNDER_WAY
        and (report.node or robot.last_beacon) == leg.to_node
    ):
        trips.arrive(session=session, trip=trip, now=now)
    publish_robot(session, robot)
    session.commit()


def get(*, session: Session, robot_id: int) -> Robot:
    """One robot, or NotFound."""
    robot = session.get(Robot, robot_id)
    if robot is None:
        raise NotFound(f"no robot {robot_id}", field="robot_id")
    return robot


def list_all(*, session: Session) -> list[Robot]:
    """Every robot, by id."""
    return list(session.scalars(select(Robot).order_by(Robot.id)))


def _move_to(robot: Robot, beacon: str) -> None:
    """Notes the robot's new closest beacon, keeping the one before it for its heading."""
    if robot.last_beacon != beacon:
        robot.previous_beacon = robot.last_beacon
        robot.last_beacon = beacon


def _fail(session: Session, trip, reason: str, now: datetime) -> None:
    """A leg that can no longer be driven: the trip is aborted and the delivery fails."""
    trips.abort(session=session, trip=trip, now=now, reason=reason)
    delivery = session.get(Delivery, trip.delivery_id)
    set_delivery_status(session, delivery, "failed", now=now, reason=reason)
