"""The lean path of `request_trip` for robots on a trip, in batches: asking again while a leg is
under way (the same leg), or while waiting at a dock before its dwell has run out (`none`).

One SELECT reads the robots' current legs (locking the robots' rows, skipping those another
transaction holds, on PostgreSQL), one UPDATE notes their signs of life. What changes a trip (a
leg still docking, a dwell that has run out, no current leg) is left to the full path, which
decides it exactly as before; so is a wrong token or an offline robot."""

from __future__ import annotations

from collections import Counter
from datetime import datetime, timedelta

from sqlalchemy import and_, bindparam, select, update
from sqlalchemy.engine import Connection

from server.models import Leg, Robot, Trip
from server.protocol import LegInfo, TripNone, TripStart
from server.services.staff import hash_token
from server.settings import Settings

_ROBOTS, _TRIPS, _LEGS = Robot.__table__, Trip.__table__, Leg.__table__
_READ = (
    select(
        _ROBOTS.c.id,
        _ROBOTS.c.token_hash,
        _ROBOTS.c.trip_id,
        _LEGS.c.kind,
        _LEGS.c.status,
        _LEGS.c.to_node,
        _LEGS.c.arrived_at,
    )
    .select_from(
        _ROBOTS.join(
            _TRIPS, and_(_TRIPS.c.id == _ROBOTS.c.trip_id, _TRIPS.c.status == "active")
        ).join(
            _LEGS,
            and_(
                _LEGS.c.trip_id == _ROBOTS.c.trip_id,
                _LEGS.c.status.in_(("active", "docking", "arrived")),
            ),
        )
    )
    .where(_ROBOTS.c.id.in_(bindparam("p_ids", expanding=True)), _ROBOTS.c.online.is_(True))
    .with_for_update(of=_ROBOTS, skip_locked=True)
)
_TOUCH = (
    update(_ROBOTS)
    .where(_ROBOTS.c.id == bindparam("p_id"))
    .values(last_seen_at=bindparam("p_now", type_=_ROBOTS.c.last_seen_at.type))
)


def trip_polls(
    connection: Connection, polls: list[tuple[int, str, datetime]], settings: Settings
) -> dict[int, TripStart | TripNone]:
    """The answers of robots on a trip whose request needs no change to it, by robot.

    `polls` are (robot id, token, time), one per robot; the robots not answered need the full
    path. Each answered robot's sign of life is stored, as the full path's would be."""
    if not polls:
        return {}
    asked = {robot_id: (hash_token(token), now) for robot_id, token, now in polls}
    rows = connection.execute(_READ, {"p_ids": list(asked)}).mappings().all()
    legs = Counter(row["id"] for row in rows)  # more than one current leg: the full path
    answers: dict[int, TripStart | TripNone] = {}
    for row in rows:
        token_hash, now = asked[row["id"]]
        if row["token_hash"] != token_hash or legs[row["id"]] != 1:
            continue
        answer = _answer(row, now, settings)
        if answer is not None:
            answers[row["id"]] = answer
    if answers:
        connection.execute(_TOUCH, [{"p_id": i, "p_now": asked[i][1]} for i in answers])
    return answers


def _answer(row, now: datetime, settings: Settings) -> TripStart | TripNone | None:
    """The full path's answer when it would change nothing; None when it would."""
    if row["status"] == "active":
        leg = LegInfo(kind=row["kind"], to=row["to_node"])
        return TripStart(trip_id=str(row["trip_id"]), leg=leg)
    if row["status"] != "arrived" or row["arrived_at"] is None:
        return None  # docking: the full path makes it arrive
    dwell = settings.load_dwell_s if row["kind"] == "pickup" else settings.receipt_dwell_s
    if dwell is not None and now >= row["arrived_at"] + timedelta(seconds=dwell):
        return None  # the dwell has run out: the full path confirms it
    return TripNone(retry_after_s=settings.retry_after_s)
