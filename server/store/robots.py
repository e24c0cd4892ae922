"""The robots' rows: locked in id order (the order every writer takes), their latest state
written back for a whole batch in one statement."""

from __future__ import annotations

import functools
from datetime import datetime
from typing import Any

from sqlalchemy import bindparam, select, update
from sqlalchemy.engine import Connection
from sqlalchemy.orm import Session

from server.models import Robot

ROBOTS = Robot.__table__
Row = dict[str, Any]  # a robot's columns by name
STATE = ("online", "last_seen_at", "layer", "battery", "docked", "last_beacon",
         "previous_beacon", "pose_x", "pose_y", "pose_yaw", "trip_id")  # fmt: skip


def lock(connection: Connection, ids: set[int]) -> dict[int, Row]:
    """The robots' rows, locked, by id (each a dict the caller may change, and compare with
    `dict(row)` kept as loaded)."""
    if not ids:
        return {}
    query = select(ROBOTS).where(ROBOTS.c.id.in_(ids)).order_by(ROBOTS.c.id).with_for_update()
    return {row["id"]: dict(row) for row in connection.execute(query).mappings()}


def write_state(connection: Connection, rows: list[Row], loaded: dict[int, Row]) -> None:
    """Writes the state columns that changed since the rows were `loaded` (by id): one
    statement for all the robots whose same columns changed (a heartbeat: its time alone)."""
    changed: dict[tuple[str, ...], list[dict[str, Any]]] = {}
    for row in rows:
        before = loaded[row["id"]]
        names = tuple(name for name in STATE if row[name] != before[name])
        if names:
            params = {f"p_{name}": row[name] for name in names}
            changed.setdefault(names, []).append({"p_id": row["id"], **params})
    for names, params in changed.items():
        connection.execute(_write_state(names), params)


@functools.cache
def _write_state(names: tuple[str, ...]) -> Any:
    """The UPDATE of these state columns, by robot id."""
    values = {name: bindparam(f"p_{name}", type_=ROBOTS.c[name].type) for name in names}
    return update(ROBOTS).where(ROBOTS.c.id == bindparam("p_id")).values(values)


def set_trip(connection: Connection, row: Row) -> None:
    """Writes what a trip changes of its robot: its trip, whether it is docked, where it is."""
    values = {name: row[name] for name in ("trip_id", "docked", "last_beacon")}
    connection.execute(update(ROBOTS).where(ROBOTS.c.id == row["id"]).values(**values))


def add(session: Session, robot: Robot) -> Robot:
    """A new robot, stored (a duplicate name raises IntegrityError)."""
    session.add(robot)
    session.flush()
    return robot


def idle(connection: Connection) -> list[tuple[int, str | None]]:
    """(id, last beacon) of the online robots without a trip."""
    rows = connection.execute(
        select(ROBOTS.c.id, ROBOTS.c.last_beacon).where(
            ROBOTS.c.online.is_(True), ROBOTS.c.trip_id.is_(None)
        )
    )
    return [(robot_id, location) for robot_id, location in rows]


def lock_idle(connection: Connection, robot_id: int) -> Row | None:
    """The robot's row, locked, if it is online, has no trip, and no one else holds it."""
    query = (
        select(ROBOTS)
        .where(ROBOTS.c.id == robot_id, ROBOTS.c.online.is_(True), ROBOTS.c.trip_id.is_(None))
        .with_for_update(skip_locked=True)
    )
    row = connection.execute(query).mappings().first()
    return None if row is None else dict(row)


def try_lock(connection: Connection, robot_id: int) -> bool:
    """Whether the robot's row is now locked for this transaction (False if another holds it)."""
    query = select(ROBOTS.c.id).where(ROBOTS.c.id == robot_id).with_for_update(skip_locked=True)
    return connection.execute(query).first() is not None


def lock_silent(connection: Connection, cutoff: datetime) -> list[Row]:
    """The online robots last heard from before `cutoff`, locked (those another writer holds
    are left for the next sweep)."""
    query = (
        select(ROBOTS)
        .where(ROBOTS.c.online.is_(True), ROBOTS.c.last_seen_at < cutoff)
        .order_by(ROBOTS.c.id)
        .with_for_update(skip_locked=True)
    )
    return [dict(row) for row in connection.execute(query).mappings()]


def get(session: Session, robot_id: int) -> Robot | None:
    """One robot, if it exists."""
    return session.get(Robot, robot_id)


def all_robots(session: Session) -> list[Robot]:
    """Every robot, by id."""
    return list(session.scalars(select(Robot).order_by(Robot.id)))


def lock_one(session: Session, robot_id: int) -> None:
    """Locks one robot's row for the session's transaction."""
    session.execute(select(ROBOTS.c.id).where(ROBOTS.c.id == robot_id).with_for_update())
