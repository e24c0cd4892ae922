"""The lean path of a beacon report: the robot's row and its leg read in one query, the
instruction decided in memory, the changes written with prepared statements.

It answers only robots that are online and not watched (the full path handles the rest:
the first move of a pickup, a wrong token, a route that no longer exists)."""

from __future__ import annotations

from collections.abc import Mapping
from datetime import datetime
from typing import Any

from sqlalchemy import JSON, Boolean, Integer, String, and_, bindparam, insert, select, update
from sqlalchemy.engine import Connection

from server.db import UTCDateTime
from server.models import Event, Leg, Robot
from server.navigation import NoRoute, decide
from server.protocol import BeaconAnswer, BeaconReport
from server.services.lean_beacon_pg import write_beacon
from server.services.maps import MapView
from server.services.staff import hash_token

_ROBOTS, _LEGS, _EVENTS = Robot.__table__, Leg.__table__, Event.__table__
_CURRENT_LEG = and_(
    _LEGS.c.trip_id == _ROBOTS.c.trip_id, _LEGS.c.status.in_(("active", "docking", "arrived"))
)
_READ = (
    select(
        _ROBOTS.c.id,
        _ROBOTS.c.token_hash,
        _ROBOTS.c.trip_id,
        _ROBOTS.c.online,
        _ROBOTS.c.watch_state,
        _ROBOTS.c.last_beacon,
        _ROBOTS.c.previous_beacon,
        _LEGS.c.id.label("leg_id"),
        _LEGS.c.status.label("leg_status"),
        _LEGS.c.to_node,
        _LEGS.c.route,
    )
    .select_from(_ROBOTS.outerjoin(_LEGS, _CURRENT_LEG))
    .where(
        _ROBOTS.c.id == bindparam("p_id", type_=Integer()),
        _ROBOTS.c.token_hash == bindparam("p_token_hash", type_=String()),
    )
    # a robot whose row another transaction holds goes to the full path (PostgreSQL)
    .with_for_update(of=_ROBOTS, skip_locked=True)
)
_MOVE = (
    update(_ROBOTS)
    .where(_ROBOTS.c.id == bindparam("p_id", type_=Integer()))
    .values(
        last_beacon=bindparam("p_beacon", type_=String()),
        previous_beacon=bindparam("p_previous", type_=String()),
        docked=False,
        watch_state=bindparam("p_watch", type_=Boolean()),
        last_seen_at=bindparam("p_now", type_=UTCDateTime()),
    )
    .returning(*_ROBOTS.c)
)
_LEG = (
    update(_LEGS)
    .where(_LEGS.c.id == bindparam("p_leg", type_=Integer()))
    .values(route=bindparam("p_route", type_=JSON()), status=bindparam("p_status", type_=String()))
)
_LOG = insert(_EVENTS).values(
    at=bindparam("p_at", type_=UTCDateTime()),
    source=bindparam("p_source", type_=String()),
    kind=bindparam("p_kind", type_=String()),
    robot_id=bindparam("p_robot", type_=Integer()),
    trip_id=bindparam("p_trip", type_=Integer()),
    data=bindparam("p_data", type_=JSON()),
)


def lean_beacon(
    *,
    connection: Connection,
    robot_id: int,
    token: str,
    report: BeaconReport,
    view: MapView,
    now: datetime,
    known: dict[int, dict[str, Any]] | None = None,
) -> tuple[BeaconAnswer, dict[str, Any]] | None:
    """The instruction and the robot's new row, or None when the full path must answer.

    `known` (PostgreSQL) holds what each robot's last lean beacon left in its row: a beacon
    decided from it is written at once, with no read first, since the write stores only if the
    robot and its leg are still so; if they are not, the row is read and decided again."""
    beacon = view.check_node(report.beacon, "beacon")
    token_hash = hash_token(token)
    remembered = known.pop(robot_id, None) if known is not None else None
    if remembered is not None and remembered["token_hash"] == token_hash:
        found = _decide_and_write(connection, remembered, beacon, report, view, now)
        if found is not None:
            return _remember(known, found)
    row = connection.execute(_READ, {"p_id": robot_id, "p_token_hash": token_hash}).mappings()
    row = row.first()
    if row is None:
        return None
    found = _decide_and_write(connection, dict(row), beacon, report, view, now)
    return None if found is None else _remember(known, found)


def _decide_and_write(
    connection: Connection,
    row: dict[str, Any],
    beacon: str,
    report: BeaconReport,
    view: MapView,
    now: datetime,
) -> tuple[BeaconAnswer, dict[str, Any], dict[str, Any]] | None:
    """The instruction, the robot's new row and what the next beacon may assume, or None if
    this row is not the lean path's (or, on PostgreSQL, is no longer as `row` says)."""
    if not row["online"] or row["watch_state"]:
        return None
    previous = row["last_beacon"] if row["last_beacon"] != beacon else row["previous_beacon"]
    answer, route = _answer(row, beacon, previous, view)
    if answer is None:
        return None
    docking = answer.instruction == "dock"
    values = {"beacon": beacon, "previous": previous, "watch": docking}
    leg = None
    if row["leg_id"] is not None and (route != row["route"] or docking):
        leg = (row["leg_id"], route, "docking" if docking else row["leg_status"])
    entries = _entries(report, answer, route, row["route"])
    write = write_beacon if connection.dialect.name == "postgresql" else _write_sqlite
    robot = write(connection, was=row, values=values, leg=leg, entries=entries, now=now)
    if robot is None:
        return None
    after = {**row, "last_beacon": beacon, "previous_beacon": previous, "watch_state": docking}
    if leg is not None:
        after.update(route=leg[1], leg_status=leg[2])
    return answer, robot, after


def _remember(known: dict | None, found: tuple) -> tuple[BeaconAnswer, dict[str, Any]]:
    answer, robot, after = found
    if known is not None:
        known[robot["id"]] = after
    return answer, robot


def _write_sqlite(
    connection: Connection,
    *,
    was: Mapping[str, Any],
    values: dict[str, Any],
    leg: tuple[int, list[str] | None, str] | None,
    entries: list[tuple[str, str, dict]],
    now: datetime,
) -> dict[str, Any]:
    """The beacon's writes on SQLite: the robot's row, the leg if it changed, the log (in the
    transaction that read `was`, which holds the database: nothing can have changed)."""
    robot_id, trip_id = was["id"], was["trip_id"]
    move = {"p_id": robot_id, "p_now": now} | {f"p_{k}": v for k, v in values.items()}
    robot = connection.execute(_MOVE, move).mappings().one()
    if leg is not None:
        connection.execute(_LEG, {"p_leg": leg[0], "p_route": leg[1], "p_status": leg[2]})
    log = {"p_at": now, "p_robot": robot_id, "p_trip": trip_id}
    connection.execute(
        _LOG,
        [{**log, "p_source": src, "p_kind": kind, "p_data": data} for src, kind, data in entries],
    )
    return dict(robot)


def _answer(
    row: Any, beacon: str, previous: str | None, view: MapView
) -> tuple[BeaconAnswer | None, list[str] | None]:
    """The decision, as the full path makes it; (None, None) if it must go there (no route)."""
    trip_ref = None if row["trip_id"] is None else str(row["trip_id"])
    if row["leg_id"] is None or row["leg_status"] not in ("active", "docking"):
        return BeaconAnswer(instruction="none", node=beacon, next=None, trip_id=trip_ref), None
    try:
        decision = decide(
            view.topology, beacon=beacon, previous=previous, goal=row["to_node"], route=row["route"]
        )
    except NoRoute:
        return None, None
    answer = BeaconAnswer(
        instruction=decision.instruction, node=beacon, next=decision.next, trip_id=trip_ref
    )
    return answer, decision.route


def _entries(
    report: BeaconReport,
    answer: BeaconAnswer,
    route: list[str] | None,
    planned: list[str] | None,
) -> list[tuple[str, str, dict]]:
    """The report, a re-planning if there was one, and the instruction, for the event log."""
    entries = [("robot", "beacon", report.model_dump(mode="json"))]
    if route is not None and route != planned:
        entries.append(("server", "replanned", {"from": report.beacon, "route": route}))
    entries.append(("server", "instruction", answer.model_dump(mode="json")))
    return entries
