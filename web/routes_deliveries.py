"""The delivery pages: the list, the new-delivery form, and each delivery's tracking page."""

from __future__ import annotations

import secrets
from typing import Annotated

from fastapi import APIRouter, Query, Request

from server.db import SessionDep
from server.schemas import DeliveryCreate, DeliveryRead
from web import adapter, forms
from web.pages import FormDep, UserDep, not_found, render, see_other

router = APIRouter(include_in_schema=False)
FIELDS = ("sender", "recipient", "pickup", "destination", "priority", "note")
ACTIONS = ("loaded", "received", "cancel")
SHOWN = 300  # deliveries listed at most, newest first
# The normal course of a delivery, as its timeline shows the steps still to come.
COURSE = adapter.STATUSES[: adapter.STATUSES.index("delivered") + 1]
DONE_MESSAGES = {"loaded": "Marked loaded: the robot leaves for the destination.",
                 "received": "Marked received: the delivery is complete.",
                 "cancel": "Cancelled.", "submitted": "Delivery submitted."}


def matches(delivery: DeliveryRead, words: list[str]) -> bool:
    """Whether every word of a search appears in the delivery's people, places, note or id."""
    haystack = " ".join(
        [f"#{delivery.id}", delivery.sender, delivery.recipient, delivery.pickup,
         delivery.destination, delivery.note or ""]
    ).casefold()
    return all(word in haystack for word in words)


@router.get("/deliveries")
def deliveries_list(
    request: Request,
    user: UserDep,
    session: SessionDep,
    status: Annotated[str | None, Query()] = None,
    q: Annotated[str | None, Query(max_length=200)] = None,
):
    """Every delivery, newest first, filtered by status and a search."""
    status = status if status in adapter.STATUSES else None
    found = adapter.list_deliveries(request, session, status)
    words = (q or "").casefold().split()
    found = [d for d in found if matches(d, words)]
    return render(request, "deliveries.html", title="Deliveries", deliveries=found[:SHOWN],
                  total=len(found), shown=SHOWN, status=status, q=q or "",
                  statuses=adapter.STATUSES)


@router.get("/deliveries/new")
def new_delivery_form(request: Request, user: UserDep, session: SessionDep):
    """The new-delivery form, its buildings from the map."""
    return _form_page(request, session, {"priority": "normal"}, {})


@router.post("/deliveries/new")
def new_delivery(request: Request, user: UserDep, form: FormDep, session: SessionDep):
    """Submits the form through the server's validation: the tracking page, or the errors."""
    values = {name: form.get(name, "").strip() for name in FIELDS}
    body, errors = forms.parse(DeliveryCreate, {**values, "note": values["note"] or None})
    raw = form.get("request_key", "")[:64]
    key = raw if raw.isascii() and raw.isalnum() else None  # sent twice: one delivery
    if body is not None:
        try:
            delivery = adapter.submit_delivery(request, session, body, user, key)
        except adapter.DomainError as exc:
            session.rollback()
            errors = forms.domain_error(exc)
        else:
            return see_other(f"/deliveries/{delivery.id}?done=submitted")
    return _form_page(request, session, values, errors, status=422, key=key)


def _form_page(request: Request, session, values: dict, errors: dict, status: int = 200,
               key: str | None = None):
    """The form; its `request_key` makes a second send of the same form (a double click, a
    retry after a dropped connection) answer the delivery the first one made."""
    return render(request, "new_delivery.html", code=status, title="New delivery",
                  values=values, errors=errors, buildings=adapter.building_names(request, session),
                  priorities=adapter.PRIORITIES, request_key=key or secrets.token_hex(16))


@router.get("/deliveries/{delivery_id}")
def tracking(
    delivery_id: int,
    request: Request,
    user: UserDep,
    session: SessionDep,
    done: Annotated[str | None, Query()] = None,
):
    """One delivery: its timeline, its robot, and the actions that apply now."""
    try:
        delivery = adapter.get_delivery(request, session, delivery_id)
    except adapter.NotFound:
        return not_found(request, f"There is no delivery #{delivery_id}.")
    return _tracking_page(request, session, delivery, done=done)


def _tracking_page(request, session, delivery: DeliveryRead, done=None, error=None, status=200):
    robot = None
    if delivery.robot_id is not None:
        robot = adapter.get_robot(request, session, delivery.robot_id)
    reached = {step.status for step in delivery.steps}
    ahead = [] if delivery.status in ("cancelled", "failed") else [
        s for s in COURSE if s not in reached and COURSE.index(s) > COURSE.index(delivery.status)
    ]
    confirmation = adapter.CONFIRMATIONS.get(delivery.status)
    message = DONE_MESSAGES.get(done or "")
    return render(request, "delivery.html", code=status, title=f"Delivery #{delivery.id}",
                  delivery=delivery, robot=robot, ahead=ahead, confirmation=confirmation,
                  cancellable=delivery.status in adapter.CANCELLABLE, message=message,
                  error=error)


@router.post("/deliveries/{delivery_id}/{action}")
def delivery_action(
    delivery_id: int, action: str, request: Request, user: UserDep, form: FormDep,
    session: SessionDep,
):
    """Loaded, received or cancel: back to the tracking page, with the server's answer."""
    if action not in ACTIONS:
        return not_found(request, f"There is no action {action!r}.")
    try:
        adapter.confirm(request, session, delivery_id, action)
    except adapter.NotFound:
        return not_found(request, f"There is no delivery #{delivery_id}.")
    except adapter.DomainError as exc:
        session.rollback()
        delivery = adapter.get_delivery(request, session, delivery_id)
        return _tracking_page(request, session, delivery, error=exc.message, status=exc.status)
    return see_other(f"/deliveries/{delivery_id}?done={action}")
