"""What the routes share: the error responses they document, and the sweep run on reads."""

from __future__ import annotations

from datetime import datetime

from fastapi import Request
from sqlalchemy.orm import Session

from server.protocol import ErrorBody
from server.services import fleet
from server.services.errors import NotFound

ERRORS = {code: {"model": ErrorBody} for code in (401, 403, 404, 409, 422)}


def sweep_on_read(request: Request, session: Session, now: datetime) -> None:
    """Brings robot liveness and dock dwells up to date before answering a read."""
    try:
        view = request.app.state.map_cache.view(session)
    except NotFound:
        view = None
    fleet.sweep(session=session, now=now, settings=request.app.state.settings, view=view)
