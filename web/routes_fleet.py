"""The fleet pages: every robot, one robot's page with its mind and events, and the live map."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Request

from server.db import SessionDep
from web import adapter, map_svg
from web.pages import FormDep, UserDep, not_found, render, see_other

router = APIRouter(include_in_schema=False)


@router.get("/fleet")
def fleet(request: Request, user: UserDep, session: SessionDep):
    """Every robot: online, layer, battery, last beacon and trip."""
    robots = adapter.list_robots(request, session)
    trips = adapter.trips_of(session, [r.trip_id for r in robots])
    return render(request, "fleet.html", title="Fleet", robots=robots, trips=trips)


@router.get("/fleet/{robot_id}")
def robot_page(robot_id: int, request: Request, user: UserDep, session: SessionDep):
    """One robot: its state, its mind (when its client reports it) and its recent events."""
    try:
        robot = adapter.get_robot(request, session, robot_id)
    except adapter.NotFound:
        return not_found(request, f"There is no robot {robot_id}.")
    trip = adapter.trips_of(session, [robot.trip_id]).get(robot.trip_id)
    return render(request, "robot.html", title=f"Robot {robot.name}", robot=robot, trip=trip,
                  mind=adapter.robot_mind(session, robot_id),
                  events=adapter.robot_events(session, robot_id))


@router.get("/map")
def live_map(
    request: Request,
    user: UserDep,
    session: SessionDep,
    done: Annotated[str | None, Query()] = None,
    tunnel: Annotated[int | None, Query()] = None,
):
    """The tunnel network with the robots on it, moved live by the stream."""
    try:
        map_read = adapter.get_map(session)
    except adapter.NotFound:
        return not_found(request, "No tunnel map has been imported yet.")
    robots = adapter.list_robots(request, session)
    trips = adapter.trips_of(session, [r.trip_id for r in robots])
    drawn = map_svg.drawing(map_read, adapter.tunnel_bends(session))
    placed = [(r, _placed(r, map_read, drawn.frame)) for r in robots]
    return render(request, "map.html", title="Live map", map=map_read, drawing=drawn,
                  placed=placed, trips=trips, live=_live_data(map_read, drawn, robots, trips),
                  message=_tunnel_message(map_read, done, tunnel))


def _tunnel_message(map_read, done: str | None, tunnel_id: int | None) -> str | None:
    """What the map says after an administrator closed or reopened a tunnel."""
    tunnel = next((t for t in map_read.tunnels if t.id == tunnel_id), None)
    if tunnel is None or done not in ("close", "open"):
        return None
    if done == "close":
        return f"Tunnel {tunnel.a} – {tunnel.b} closed: no route is planned through it."
    return f"Tunnel {tunnel.a} – {tunnel.b} reopened."


def _placed(robot, map_read, frame):
    where = map_svg.robot_position(robot, map_read)
    return None if where is None else frame.point(*where)


def _live_data(map_read, drawn, robots, trips) -> dict:
    """What the map's script starts from: the frame, the beacons, the robots and their trips."""
    frame = drawn.frame
    return {
        "frame": {"min_x": frame.min_x, "max_y": frame.max_y, "margin": frame.margin},
        "nodes": {n.name: [n.x, n.y] for n in map_read.nodes},
        "robots": [r.model_dump(mode="json") for r in robots],
        "trips": {k: t.model_dump(mode="json") for k, t in trips.items()},
    }


@router.post("/map/tunnels/{tunnel_id}/{action}")
def tunnel_action(
    tunnel_id: int, action: str, request: Request, user: UserDep, form: FormDep,
    session: SessionDep,
):
    """An administrator closes or reopens a tunnel; back to the map."""
    if action not in ("close", "open"):
        return not_found(request, f"There is no tunnel action {action!r}.")
    try:
        adapter.require_admin(user)
        adapter.set_tunnel_open(request, session, tunnel_id, open_=action == "open")
    except adapter.NotFound:
        return not_found(request, f"There is no tunnel {tunnel_id}.")
    except adapter.DomainError as exc:
        return render(request, "error.html", code=exc.status, title="Not allowed",
                      message=exc.message)
    return see_other(f"/map?done={action}&tunnel={tunnel_id}")
