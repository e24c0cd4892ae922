"""Status changes of deliveries and trips: each one stored, logged and published."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy.orm import Session

from server.models import Delivery, Robot
from server.schemas import delivery_read, robot_read
from server.services import events

REASON_SET_BY = ("queued", "failed", "cancelled")  # statuses whose reason replaces the last


def status_change(status: str, reason: str | None, now: datetime) -> dict[str, object]:
    """The delivery's columns a move to `status` sets: the status, the time, and the reason if
    one is given or the status sets it (a move to one of those without a reason clears an
    earlier one). The one rule for ORM deliveries (`set_delivery_status`) and for the plain
    rows of trip changes."""
    fields: dict[str, object] = {"status": status, "updated_at": now}
    if reason is not None or status in REASON_SET_BY:
        fields["reason"] = reason
    return fields


def set_delivery_status(
    session: Session,
    delivery: Delivery,
    status: str,
    *,
    now: datetime,
    reason: str | None = None,
    source: str = "server",
) -> None:
    """Moves a delivery to a new status, recording the step with its time and reason."""
    from server.models import DeliveryStep

    for column, value in status_change(status, reason, now).items():
        setattr(delivery, column, value)
    delivery.steps.append(DeliveryStep(status=status, at=now, reason=reason))
    events.log(
        session,
        at=now,
        source=source,
        kind=f"delivery_{status}",
        robot_id=delivery.robot_id,
        delivery_id=delivery.id,
        trip_id=delivery.trip_id,
        data={"reason": reason},
    )
    publish_delivery(session, delivery)


def publish_delivery(session: Session, delivery: Delivery) -> None:
    """Queues the delivery's new state for the stream."""
    events.publish(session, "delivery", delivery_read(delivery).model_dump(mode="json"))


def publish_robot(session: Session, robot: Robot) -> None:
    """Queues the robot's new state for the stream."""
    events.publish(session, "robot", robot_read(robot).model_dump(mode="json"))
