"""`GET /api/v1/stream`: robot, delivery and trip changes as Server-Sent Events."""

from __future__ import annotations

import json
from collections.abc import AsyncIterator
from typing import Annotated

from fastapi import APIRouter, Query, Request
from sse_starlette import EventSourceResponse

from server.db import SessionDep
from server.deps import StaffDep
from server.routes.common import ERRORS
from server.runtime.stream import EventBus
from server.services.errors import Invalid

router = APIRouter(tags=["stream"], responses=ERRORS)
KINDS = ("robot", "delivery", "trip")


@router.get("/stream")
async def stream(
    request: Request,
    _who: StaffDep,
    session: SessionDep,
    types: Annotated[str | None, Query(description="robot,delivery,trip")] = None,
):
    """Every robot, delivery and trip change as it happens (event name = kind, data = JSON)."""
    kinds = _kinds(types)
    session.close()  # the stream runs for long: hold no transaction (nor SQLite's write lock)
    bus: EventBus = request.app.state.bus
    return EventSourceResponse(_events(bus, kinds), ping=15)


def _kinds(types: str | None) -> set[str]:
    if not types:
        return set(KINDS)
    kinds = {t.strip() for t in types.split(",") if t.strip()}
    unknown = kinds - set(KINDS)
    if unknown:
        raise Invalid(f"unknown event types: {', '.join(sorted(unknown))}", field="types")
    return kinds


async def _events(bus: EventBus, kinds: set[str]) -> AsyncIterator[dict[str, str]]:
    """Subscribes, then yields each matching message until the bus closes."""
    queue = bus.subscribe()
    try:
        yield {"event": "hello", "data": json.dumps({"kinds": sorted(kinds)})}
        while (message := await queue.get()) is not None:
            kind, payload = message
            if kind in kinds:
                yield {"event": kind, "data": json.dumps(payload)}
    finally:
        bus.unsubscribe(queue)
