"""Deliveries, their steps and the request keys they were submitted with."""

from __future__ import annotations

from typing import Any

from sqlalchemy import insert, select, update
from sqlalchemy.engine import Connection
from sqlalchemy.orm import Session, selectinload

from server.models import Delivery, DeliveryRequestKey, DeliveryStep

DELIVERIES, STEPS = Delivery.__table__, DeliveryStep.__table__
Row = dict[str, Any]
CHANGING = ("status", "updated_at", "reason", "robot_id", "trip_id")  # what a trip changes


def row(connection: Connection, delivery_id: int) -> Row:
    """The delivery's columns."""
    query = select(DELIVERIES).where(DELIVERIES.c.id == delivery_id)
    return dict(connection.execute(query).mappings().one())


def rows(connection: Connection, ids: set[int]) -> dict[int, Row]:
    """The deliveries' columns, by id."""
    if not ids:
        return {}
    query = select(DELIVERIES).where(DELIVERIES.c.id.in_(ids))
    return {found["id"]: dict(found) for found in connection.execute(query).mappings()}


def steps(connection: Connection, delivery_id: int) -> list[Row]:
    """The delivery's steps so far (status, at, reason), in order."""
    rows = connection.execute(
        select(STEPS.c.status, STEPS.c.at, STEPS.c.reason)
        .where(STEPS.c.delivery_id == delivery_id)
        .order_by(STEPS.c.id)
    )
    return [dict(step) for step in rows.mappings()]


def write(connection: Connection, delivery: Row, new_steps: list[Row]) -> None:
    """Writes what a trip changed of its delivery, and the delivery's new steps."""
    values = {name: delivery[name] for name in CHANGING}
    connection.execute(update(DELIVERIES).where(DELIVERIES.c.id == delivery["id"]).values(**values))
    if new_steps:
        connection.execute(insert(STEPS), new_steps)


def queued(connection: Connection) -> list[tuple[int, bool, Any, str, str]]:
    """(id, urgent, created_at, pickup, destination) of the queued deliveries."""
    rows = connection.execute(
        select(
            DELIVERIES.c.id,
            DELIVERIES.c.urgent,
            DELIVERIES.c.created_at,
            DELIVERIES.c.pickup,
            DELIVERIES.c.destination,
        ).where(DELIVERIES.c.status == "queued")
    )
    return [tuple(found) for found in rows]


def claim_queued(connection: Connection, delivery_id: int) -> Row | None:
    """The delivery's row, locked, if it is still queued and no one else holds it."""
    query = (
        select(DELIVERIES)
        .where(DELIVERIES.c.id == delivery_id, DELIVERIES.c.status == "queued")
        .with_for_update(skip_locked=True)
    )
    found = connection.execute(query).mappings().first()
    return None if found is None else dict(found)


def add(session: Session, delivery: Delivery) -> Delivery:
    """A new delivery, stored (its id given)."""
    session.add(delivery)
    session.flush()
    return delivery


def get(session: Session, delivery_id: int) -> Delivery | None:
    """One delivery with its steps."""
    return session.get(Delivery, delivery_id, options=[selectinload(Delivery.steps)])


def all_deliveries(session: Session, status: str | None = None) -> list[Delivery]:
    """All deliveries with their steps, newest first, optionally of one status."""
    query = select(Delivery).options(selectinload(Delivery.steps)).order_by(Delivery.id.desc())
    if status is not None:
        query = query.where(Delivery.status == status)
    return list(session.scalars(query))


def robot_of(session: Session, delivery_id: int) -> int | None:
    """The robot carrying the delivery, if any."""
    return session.scalar(select(Delivery.robot_id).where(Delivery.id == delivery_id))


def lock(session: Session, delivery_id: int) -> Delivery | None:
    """The delivery with its steps, locked."""
    return session.scalars(
        select(Delivery)
        .where(Delivery.id == delivery_id)
        .with_for_update()
        .options(selectinload(Delivery.steps))
    ).first()


def request_key(session: Session, caller: str, key: str) -> DeliveryRequestKey | None:
    """The request key a caller sent before, if any."""
    query = select(DeliveryRequestKey).where(
        DeliveryRequestKey.caller == caller, DeliveryRequestKey.key == key
    )
    return session.scalars(query).first()


def keep_request_key(session: Session, row: DeliveryRequestKey) -> None:
    """Remembers a request key (committed with its delivery)."""
    session.add(row)
