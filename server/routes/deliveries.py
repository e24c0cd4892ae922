"""Mail requests: submit, read, and the staff's confirmations."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Header, Query, Request

from server.db import SessionDep
from server.deps import NowDep, SettingsDep, StaffDep, ViewDep
from server.protocol import Name
from server.routes.common import ERRORS, RowId
from server.schemas import DeliveryCreate, DeliveryRead, DeliveryStatus, EmptyBody, delivery_read
from server.services import deliveries
from server.services.request_keys import RequestKey
from server.services.robot_calls import Call

router = APIRouter(tags=["deliveries"], responses=ERRORS)


@router.post("/deliveries", response_model=DeliveryRead, status_code=201)
async def submit(
    body: DeliveryCreate,
    request: Request,
    who: StaffDep,
    now: NowDep,
    idempotency_key: Annotated[Name | None, Header(alias="Idempotency-Key", max_length=200)] = None,
):
    """Queues a delivery between two buildings joined by open tunnels (the answer says
    `queued`); an idle robot is assigned right after. Both are written by the robots' writer,
    which writes the robots' rows: the submission never waits for them, nor they for it.
    A retry with the same `Idempotency-Key` answers the delivery the first one made."""
    key = RequestKey(f"{who.kind}:{who.id}", idempotency_key) if idempotency_key else None
    job = Call(deliveries.submit_and_dispatch, now, kwargs={"request": body, "request_key": key})
    return await request.app.state.robot_writer.run(job)


@router.get("/deliveries", response_model=list[DeliveryRead])
def list_deliveries(
    _who: StaffDep, session: SessionDep, status: Annotated[DeliveryStatus | None, Query()] = None
):
    """The deliveries (newest first), optionally of one status."""
    return [delivery_read(d) for d in deliveries.list_all(session=session, status=status)]


@router.get("/deliveries/{delivery_id}", response_model=DeliveryRead)
def get_delivery(delivery_id: RowId, _who: StaffDep, session: SessionDep):
    """One delivery with the time of each step."""
    return delivery_read(deliveries.get(session=session, delivery_id=delivery_id))


@router.post("/deliveries/{delivery_id}/loaded", response_model=DeliveryRead)
def loaded(
    delivery_id: RowId,
    _body: EmptyBody,
    _who: StaffDep,
    session: SessionDep,
    view: ViewDep,
    now: NowDep,
    settings: SettingsDep,
):
    """The mail is aboard the robot at the pickup dock."""
    return delivery_read(
        deliveries.confirm_loaded(
            session=session, delivery_id=delivery_id, now=now, settings=settings, view=view
        )
    )


@router.post("/deliveries/{delivery_id}/received", response_model=DeliveryRead)
def received(
    delivery_id: RowId,
    _body: EmptyBody,
    _who: StaffDep,
    session: SessionDep,
    view: ViewDep,
    now: NowDep,
    settings: SettingsDep,
):
    """The recipient has taken the mail at the destination dock."""
    return delivery_read(
        deliveries.confirm_received(
            session=session, delivery_id=delivery_id, now=now, settings=settings, view=view
        )
    )


@router.post("/deliveries/{delivery_id}/cancel", response_model=DeliveryRead)
def cancel(delivery_id: RowId, _body: EmptyBody, _who: StaffDep, session: SessionDep, now: NowDep):
    """Cancels a delivery whose mail is not aboard yet."""
    return delivery_read(deliveries.cancel(session=session, delivery_id=delivery_id, now=now))
