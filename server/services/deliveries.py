"""Mail requests: submitting, reading, and the staff's confirmations and cancellations."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy.exc import SQLAlchemyError
from sqlalchemy.orm import Session

from server.models import Delivery
from server.schemas import DeliveryCreate, DeliveryRead, delivery_read
from server.services import events, trips
from server.services.dispatch import dispatch_queue
from server.services.errors import Conflict, Invalid, NotFound
from server.services.maps import MapView
from server.services.request_keys import RequestKey
from server.services.status import set_delivery_status, status_change
from server.settings import Settings
from server.store import deliveries as store
from server.store import robots as robot_rows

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
        **status_change("queued", None, now),
        created_at=now,
        steps=[],  # new: nothing to load
    )
    store.add(session, delivery)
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
    queued = delivery_read(delivery)
    dispatch(session=session, view=view, now=now)
    return queued


def dispatch(*, session: Session, view: MapView, now: datetime) -> int:
    """Hands queued deliveries to idle robots now, rather than at their next poll, and commits.
    If assigning fails, the deliveries stay queued for the robots' next polls."""
    messages: list[tuple[str, dict]] = []
    try:
        with session.begin_nested():
            started = dispatch_queue(
                session.connection(),
                view=view,
                now=now,
                publish=lambda kind, body: messages.append((kind, body)),
            )
    except SQLAlchemyError:  # fmt: skip
        started, messages = 0, []
    for kind, body in messages:  # out with the commit, unless assigning failed
        events.publish(session, kind, body)
    session.commit()
    return started


def get(*, session: Session, delivery_id: int) -> Delivery:
    """One delivery with its steps, or NotFound."""
    delivery = store.get(session, delivery_id)
    if delivery is None:
        raise NotFound(f"no delivery {delivery_id}", field="delivery_id")
    return delivery


def list_all(*, session: Session, status: str | None = None) -> list[Delivery]:
    """All deliveries, newest first, optionally of one status."""
    return store.all_deliveries(session, status)


def confirm_loaded(
    *, session: Session, delivery_id: int, now: datetime, settings: Settings, view: MapView
) -> Delivery:
    """Staff confirm the mail is aboard: the delivery leg can start."""
    delivery = _locked(session, delivery_id)
    _expect(delivery, "awaiting_load", "loaded")
    trips.loaded(session=session, trip_id=delivery.trip_id, now=now, view=view, source="staff")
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
        trip_id=delivery.trip_id,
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
        trips.abort(session=session, trip_id=delivery.trip_id, now=now, reason="delivery cancelled")
    set_delivery_status(
        session, delivery, "cancelled", now=now, reason="cancelled by staff", source="staff"
    )
    session.commit()
    return delivery


def _locked(session: Session, delivery_id: int) -> Delivery:
    """The delivery, locked, after its robot (robot calls lock the robot first: same order)."""
    robot_id = store.robot_of(session, delivery_id)
    if robot_id is not None:
        robot_rows.lock_one(session, robot_id)
    delivery = store.lock(session, delivery_id)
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
