"""Mail requests: submitting, reading, and the staff's confirmations and cancellations."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import select
from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session, selectinload

from server.models import Delivery, Robot, Trip
from server.schemas import DeliveryCreate, DeliveryRead, delivery_read
from server.services import trips
from server.services.errors import Conflict, Invalid, NotFound
from server.services.maps import MapView
from server.services.request_keys import RequestKey
from server.services.status import set_delivery_status
from server.settings import Settings

CANCELLABLE = ("queued", "assigned", "picking_up", "awaiting_load")


def submit(*, session: Session, request: DeliveryCreate, view: MapView, now: datetime) -> Delivery:
    """Validates a mail request (known buildings, an open route between them), queues it and
    commits."""
    delivery = queue(session=session, request=request, view=view, now=now)
    session.commit()
    return delivery


def queue(*, session: Session, request: DeliveryCreate, view: MapView, now: datetime) -> Delivery:
    """Validates a mail request and adds it to the queue, uncommitted."""
    pickup = view.node_of(request.pickup, "pickup")
    destination = view.node_of(request.destination, "destination")
    if pickup == destination:
        raise Invalid("pickup and destination are the same building", field="destination")
    if view.topology.route(pickup, destination) is None:
        raise Invalid(
            f"no open tunnel route from {request.pickup} to {request.destination}",
            field="destination",
            code="no_route",
        )
    delivery = Delivery(
        **request.model_dump(),
        urgent=request.priority == "urgent",
        status="queued",
        created_at=now,
        updated_at=now,
    )
    session.add(delivery)
    session.flush()
    set_delivery_status(session, delivery, "queued", now=now, source="staff")
    return delivery


def submit_and_dispatch(
    *,
    session: Session,
    request: DeliveryCreate,
    view: MapView,
    now: datetime,
    request_key: RequestKey | None = None,
) -> DeliveryRead:
    """Queues a mail request, then hands it to an idle robot at once (`dispatch`); with a
    request key the caller used before, the delivery that key made, and nothing new."""
    if request_key is not None and (earlier := request_key.earlier(session, request)):
        return delivery_read(get(session=session, delivery_id=earlier))
    delivery = queue(session=session, request=request, view=view, now=now)
    if request_key is not None:
        request_key.keep(session, request, delivery, now)
    session.commit()
    queued = delivery_read(delivery)
    dispatch(session=session, view=view, now=now)
    return queued


def dispatch(*, session: Session, view: MapView, now: datetime) -> int:
    """Hands queued deliveries to idle robots now, rather than at their next poll, and commits.
    If assigning fails, the deliveries stay queued for the robots' next polls."""
    try:
        with session.begin_nested():
            started = trips.dispatch_queue(session=session, view=view, now=now)
    except SQLAlchemyError:
        started = 0
    session.commit()
    return started


def get(*, session: Session, delivery_id: int) -> Delivery:
    """One delivery with its steps, or NotFound."""
    delivery = session.get(Delivery, delivery_id, options=[selectinload(Delivery.steps)])
    if delivery is None:
        raise NotFound(f"no delivery {delivery_id}", field="delivery_id")
    return delivery


def list_all(*, session: Session, status: str | None = None) -> list[Delivery]:
    """All deliveries, newest first, optionally of one status."""
    query = select(Delivery).options(selectinload(Delivery.steps)).order_by(Delivery.id.desc())
    if status is not None:
        query = query.where(Delivery.status == status)
    return list(session.scalars(query))


def confirm_loaded(
    *, session: Session, delivery_id: int, now: datetime, settings: Settings, view: MapView
) -> Delivery:
    """Staff confirm the mail is aboard: the delivery leg can start."""
    delivery = _locked(session, delivery_id)
    _expect(delivery, "awaiting_load", "loaded")
    trips.loaded(session=session, trip=_trip(session, delivery), now=now, view=view, source="staff")
    session.commit()
    return delivery


def confirm_received(
    *, session: Session, delivery_id: int, now: datetime, settings: Settings, view: MapView
) -> Delivery:
    """Staff confirm the recipient has the mail: the delivery is done."""
    delivery = _locked(session, delivery_id)
    _expect(delivery, "awaiting_receipt", "received")
    trips.received(
        session=session,
        trip=_trip(session, delivery),
        now=now,
        settings=settings,
        view=view,
        source="staff",
    )
    session.commit()
    return delivery


def cancel(*, session: Session, delivery_id: int, now: datetime) -> Delivery:
    """Cancels a delivery whose mail is not yet aboard; its robot, if any, is freed."""
    delivery = _locked(session, delivery_id)
    if delivery.status not in CANCELLABLE:
        raise Conflict(
            f"a delivery that is {delivery.status} cannot be cancelled", code="bad_status"
        )
    if delivery.trip_id is not None:
        trips.abort(
            session=session, trip=_trip(session, delivery), now=now, reason="delivery cancelled"
        )
    set_delivery_status(
        session, delivery, "cancelled", now=now, reason="cancelled by staff", source="staff"
    )
    session.commit()
    return delivery


def _locked(session: Session, delivery_id: int) -> Delivery:
    """The delivery, locked, after its robot (robot calls lock the robot first: same order)."""
    robot_id = session.scalar(select(Delivery.robot_id).where(Delivery.id == delivery_id))
    if robot_id is not None:
        session.scalars(select(Robot).where(Robot.id == robot_id).with_for_update()).first()
    delivery = session.scalars(
        select(Delivery)
        .where(Delivery.id == delivery_id)
        .with_for_update()
        .options(selectinload(Delivery.steps))
    ).first()
    if delivery is None:
        raise NotFound(f"no delivery {delivery_id}", field="delivery_id")
    return delivery


def _expect(delivery: Delivery, status: str, action: str) -> None:
    if delivery.status != status:
        raise Conflict(
            f"delivery {delivery.id} is {delivery.status}, not {status}: "
            f"it cannot be marked {action}",
            code="bad_status",
        )


def _trip(session: Session, delivery: Delivery) -> Trip:
    trip = session.get(Trip, delivery.trip_id)
    assert trip is not None, "a delivery under way always has its trip"
    session.get(Robot, trip.robot_id)
    return trip
