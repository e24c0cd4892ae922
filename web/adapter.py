"""The pages' one door into the dispatch server: every read and write the pages make.

Each function takes the request (for the app's clock, settings and map cache) and a session,
and calls the server's own services, so the rules stay where the server keeps them. When the
server's layout changes, this is the file that follows it.
"""

from __future__ import annotations

from typing import Any, get_args

import anyio.from_thread
from fastapi import Request, Response
from sqlalchemy.orm import Session

from server.deps import SESSION_COOKIE
from server.models import Event
from server.routes.maps import get_map as map_route
from server.routes.session import guarded_sign_in
from server.routes.session import set_session_cookie as session_cookie
from server.schemas import (
    DeliveryCreate,
    DeliveryRead,
    DeliveryStatus,
    MapRead,
    Principal,
    Priority,
    RobotRead,
    TripRead,
    delivery_read,
    robot_read,
    trip_read,
)
from server.services import deliveries, maps, robots, staff
from server.services.deliveries import CANCELLABLE
from server.services.errors import DomainError, Invalid, NotFound
from server.services.request_keys import RequestKey
from server.services.robot_calls import Call
from server.store import events as log_rows
from server.store import trips as trip_rows

__all__ = ["CANCELLABLE", "DomainError", "Invalid", "NotFound", "STATUSES", "PRIORITIES"]

STATUSES: tuple[str, ...] = get_args(DeliveryStatus)
PRIORITIES: tuple[str, ...] = get_args(Priority)
# The confirmation each waiting status asks staff for (the server refuses it in any other).
CONFIRMATIONS = {"awaiting_load": "loaded", "awaiting_receipt": "received"}


def _now(request: Request):
    return request.app.state.clock()


def _view(request: Request, session: Session):
    return request.app.state.map_cache.view(session)


# --- who is signed in -------------------------------------------------------------------


def session_token(request: Request) -> str | None:
    """The browser's session secret (the server's session cookie), if it sent one."""
    return request.cookies.get(SESSION_COOKIE) or None


def signed_in(request: Request, session: Session) -> Principal | None:
    """The staff member whose session cookie this is, if it is valid."""
    token = session_token(request)
    if token is None:
        return None
    return staff.principal_from_session(session=session, token=token, now=_now(request))


def sign_in(request: Request, session: Session, name: str, password: str) -> str:
    """Checks the password under the server's attempt limit and opens a session; returns its
    secret (Unauthenticated if wrong, TooManyAttempts while locked out)."""
    settings = request.app.state.settings
    _user, token = guarded_sign_in(request, session, name, password, _now(request), settings)
    return token


def set_session_cookie(request: Request, response: Response, token: str) -> None:
    """Sets the session cookie as the API's `POST /session` does."""
    session_cookie(request, response, token, request.app.state.settings)


def sign_out(request: Request, session: Session, response: Response) -> None:
    """Ends the browser's session and clears its cookie."""
    token = session_token(request)
    if token is not None:
        staff.sign_out(session=session, token=token)
    response.delete_cookie(SESSION_COOKIE)


# --- deliveries -------------------------------------------------------------------------


def submit_delivery(request: Request, session: Session, body: DeliveryCreate, who: Principal,
                    key: str | None) -> DeliveryRead:
    """Queues a delivery through the server's one validation and dispatch, written by the
    robots' writer as the API's submissions are (called from a page's worker thread); a `key`
    sent before answers its delivery, as `Idempotency-Key` does. The page's own transaction
    ends first, so that it holds no lock the writer waits for."""
    session.commit()
    request_key = RequestKey(f"{who.kind}:{who.id}", key) if key else None
    job = Call(deliveries.submit_and_dispatch, _now(request),
               kwargs={"request": body, "request_key": request_key})
    return anyio.from_thread.run(request.app.state.robot_writer.run, job)


def building_names(request: Request, session: Session) -> list[str]:
    """The buildings of the map in use, sorted, as a form offers them."""
    return sorted(_view(request, session).buildings)


def list_deliveries(
    request: Request, session: Session, status: str | None = None
) -> list[DeliveryRead]:
    """The deliveries, newest first, optionally of one status."""
    return [delivery_read(d) for d in deliveries.list_all(session=session, status=status)]


def get_delivery(request: Request, session: Session, delivery_id: int) -> DeliveryRead:
    """One delivery with its steps (NotFound if there is none)."""
    return delivery_read(deliveries.get(session=session, delivery_id=delivery_id))


def confirm(request: Request, session: Session, delivery_id: int, action: str) -> DeliveryRead:
    """Runs a staff action on a delivery: `loaded`, `received` or `cancel`."""
    now, settings = _now(request), request.app.state.settings
    if action == "cancel":
        return delivery_read(deliveries.cancel(session=session, delivery_id=delivery_id, now=now))
    service = {"loaded": deliveries.confirm_loaded, "received": deliveries.confirm_received}[action]
    view = _view(request, session)
    done = service(
        session=session, delivery_id=delivery_id, now=now, settings=settings, view=view
    )
    return delivery_read(done)


# --- robots and trips -------------------------------------------------------------------


def list_robots(request: Request, session: Session) -> list[RobotRead]:
    """Every robot with its latest state."""
    return [robot_read(r) for r in robots.list_all(session=session)]


def get_robot(request: Request, session: Session, robot_id: int) -> RobotRead:
    """One robot with its latest state (NotFound if there is none)."""
    return robot_read(robots.get(session=session, robot_id=robot_id))


def trips_of(session: Session, trip_ids: list[str]) -> dict[str, TripRead]:
    """The trips with these ids (the robots' trips under way), by id."""
    ids = [int(t) for t in trip_ids if t is not None]
    if not ids:
        return {}
    return {str(t.id): trip_read(t) for t in trip_rows.by_ids(session, ids)}


def robot_events(session: Session, robot_id: int, limit: int = 40) -> list[Event]:
    """The robot's latest entries in the event log, newest first."""
    return log_rows.latest(session, robot_id, limit)


def robot_mind(session: Session, robot_id: int) -> dict[str, Any] | None:
    """The `mind` summary of the robot's latest state report, if its client sends one."""
    data = log_rows.latest_data(session, robot_id, "state")
    mind = (data or {}).get("mind")
    return mind if isinstance(mind, dict) else None


# --- the map ----------------------------------------------------------------------------


def get_map(session: Session) -> MapRead:
    """The map in use, exactly as `GET /api/v1/map` answers it (NotFound before one exists)."""
    return map_route(None, session)


def tunnel_bends(session: Session) -> dict[tuple[str, str], list[list[float]]]:
    """The bends (`via` points) of the map file's tunnels, by their two nodes."""
    source = maps.current_map(session).source or {}
    return {(t["a"], t["b"]): t["via"] for t in source.get("tunnels", []) if t.get("via")}


def set_tunnel_open(request: Request, session: Session, tunnel_id: int, open_: bool) -> None:
    """Closes or reopens a tunnel (the caller has checked the user is an admin)."""
    maps.set_tunnel_open(session=session, tunnel_id=tunnel_id, open_=open_, now=_now(request))
    request.app.state.map_cache.invalidate()


def require_admin(principal: Principal) -> None:
    """Refuses a user who is not an administrator (Forbidden)."""
    staff.require_admin(principal)
