"""Trips and their legs as plain rows: read for a batch of robots in two queries, a new trip
inserted, a trip's changes written back in a few statements."""

from __future__ import annotations

from datetime import datetime
from types import SimpleNamespace
from typing import Any

from sqlalchemy import bindparam, insert, select, update
from sqlalchemy.engine import Connection
from sqlalchemy.orm import Session

from server.models import Leg, Trip

TRIPS, LEGS = Trip.__table__, Leg.__table__
LEG_FIELDS = ("status", "route", "started_at", "arrived_at", "done_at")
TRIP_FIELDS = ("status", "ended_at", "reason")
_UPDATE_LEG = (
    update(LEGS)
    .where(LEGS.c.id == bindparam("p_id"))
    .values({name: bindparam(f"p_{name}", type_=LEGS.c[name].type) for name in LEG_FIELDS})
)


def load(connection: Connection, trip_ids: set[int]) -> dict[int, SimpleNamespace]:
    """The trips with their legs (in order), by id."""
    if not trip_ids:
        return {}
    rows = connection.execute(select(TRIPS).where(TRIPS.c.id.in_(trip_ids))).mappings()
    trips = {row["id"]: SimpleNamespace(**row, legs=[]) for row in rows}
    legs = connection.execute(
        select(LEGS).where(LEGS.c.trip_id.in_(trip_ids)).order_by(LEGS.c.trip_id, LEGS.c.seq)
    ).mappings()
    for leg in legs:
        trips[leg["trip_id"]].legs.append(SimpleNamespace(**leg))
    return trips


def create(connection: Connection, values: dict[str, Any]) -> int:
    """A new trip's id (robot_id, delivery_id, status, created_at); its legs come with `write`."""
    return connection.execute(insert(TRIPS).values(**values).returning(TRIPS.c.id)).scalar_one()


def new_leg(trip_id: int, seq: int, kind: str, node: str) -> SimpleNamespace:
    """A new leg, pending (no id until written)."""
    return SimpleNamespace(id=None, trip_id=trip_id, seq=seq, kind=kind, to_node=node,
                           status="pending", route=None, started_at=None, arrived_at=None,
                           done_at=None)  # fmt: skip


def write(connection: Connection, trip: SimpleNamespace, *, ended: bool) -> None:
    """Writes the trip's legs (the new ones inserted, with their ids), and its status if it
    `ended`."""
    new = [leg for leg in trip.legs if leg.id is None]
    old = [leg for leg in trip.legs if leg.id is not None]
    if new:
        values = [{k: v for k, v in vars(leg).items() if k != "id"} for leg in new]
        query = insert(LEGS).returning(LEGS.c.id, sort_by_parameter_order=True)
        for leg, leg_id in zip(new, connection.execute(query, values).scalars(), strict=True):
            leg.id = leg_id
    if old:
        write_legs(connection, old)
    if ended:
        values = {name: getattr(trip, name) for name in TRIP_FIELDS}
        connection.execute(update(TRIPS).where(TRIPS.c.id == trip.id).values(**values))


def write_legs(connection: Connection, legs: list[SimpleNamespace]) -> None:
    """Writes the legs' status, route and times."""
    params = [{f"p_{name}": getattr(leg, name) for name in ("id", *LEG_FIELDS)} for leg in legs]
    connection.execute(_UPDATE_LEG, params)


def due_dwells(connection: Connection, kind: str, arrived_by: datetime) -> list[tuple[int, int]]:
    """(trip, robot) of the active trips whose `kind` leg has waited at its dock since
    `arrived_by` or before."""
    rows = connection.execute(
        select(TRIPS.c.id, TRIPS.c.robot_id)
        .join(LEGS, LEGS.c.trip_id == TRIPS.c.id)
        .where(
            TRIPS.c.status == "active",
            LEGS.c.status == "arrived",
            LEGS.c.kind == kind,
            LEGS.c.arrived_at <= arrived_by,
        )
    )
    return [(trip_id, robot_id) for trip_id, robot_id in rows]


def by_ids(session: Session, ids: list[int]) -> list[Trip]:
    """The trips with these ids, with their legs."""
    return list(session.scalars(select(Trip).where(Trip.id.in_(ids))))
