"""The queries of the dock rule: where the online robots are and which docks their legs need."""

from __future__ import annotations

from sqlalchemy import select, text
from sqlalchemy.engine import Connection

from server.domain.docks import Place
from server.domain.trip import UNDER_WAY
from server.models import Leg, Robot

_ROBOTS, _LEGS = Robot.__table__, Leg.__table__
CURRENT = (*UNDER_WAY, "arrived")  # a leg that ends at its dock holds it until it is done
LEG_START_LOCK = 0x48455244  # PostgreSQL's advisory lock around every leg start ("HERD")


def places(connection: Connection) -> list[Place]:
    """Every online robot: its last beacon, where its current leg ends, and the dock of the
    next leg it waits to start (a trip with no leg under way or arrived)."""
    robots = connection.execute(
        select(_ROBOTS.c.id, _ROBOTS.c.last_beacon, _ROBOTS.c.trip_id).where(
            _ROBOTS.c.online.is_(True)
        )
    ).all()
    legs = connection.execute(
        select(_ROBOTS.c.id, _LEGS.c.seq, _LEGS.c.status, _LEGS.c.to_node)
        .join(_LEGS, _LEGS.c.trip_id == _ROBOTS.c.trip_id)
        .where(_ROBOTS.c.online.is_(True), _LEGS.c.status.in_((*CURRENT, "pending")))
        .order_by(_ROBOTS.c.id, _LEGS.c.seq)
    ).all()
    current: dict[int, str] = {}
    pending: dict[int, str] = {}
    for robot_id, _seq, status, to_node in legs:
        if status in CURRENT:
            current.setdefault(robot_id, to_node)
        else:
            pending.setdefault(robot_id, to_node)
    return [
        Place(
            robot=robot_id,
            at=at,
            heading=current.get(robot_id),
            waiting_for=None if robot_id in current else pending.get(robot_id),
            idle=trip_id is None,
        )
        for robot_id, at, trip_id in robots
    ]


def pending_to(connection: Connection, dock: str, robot_id: int) -> bool:
    """Whether another online robot's trip has a leg to `dock` not started yet (one small
    query: an idle robot asks it before the dock rule looks at the whole fleet)."""
    found = connection.execute(
        select(_LEGS.c.id)
        .join(_ROBOTS, _ROBOTS.c.trip_id == _LEGS.c.trip_id)
        .where(
            _ROBOTS.c.online.is_(True),
            _ROBOTS.c.id != robot_id,
            _LEGS.c.to_node == dock,
            _LEGS.c.status == "pending",
        )
        .limit(1)
    ).first()
    return found is not None


def lock_leg_starts(connection: Connection) -> None:
    """Every leg starts under this lock: on PostgreSQL a transaction-wide advisory lock, so that
    two transactions (a robots' batch, the sweep, a staff call) never both find a dock free and
    start legs towards it; each sees the legs the one before it committed. SQLite has one
    writer at a time already."""
    if connection.dialect.name == "postgresql":
        connection.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": LEG_START_LOCK})
