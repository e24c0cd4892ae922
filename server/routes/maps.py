"""The tunnel map: reading it, closing and reopening tunnels."""

from __future__ import annotations

from fastapi import APIRouter, Request

from server.db import SessionDep
from server.deps import AdminDep, NowDep, StaffDep
from server.routes.common import ERRORS, RowId
from server.schemas import MapRead, NodeRead, TunnelRead
from server.services import maps

router = APIRouter(tags=["map"], responses=ERRORS)


@router.get("/map", response_model=MapRead)
def get_map(_who: StaffDep, session: SessionDep):
    """The map in use: nodes, tunnels (open or closed) and buildings."""
    row = maps.current_map(session)
    return MapRead(
        id=row.id,
        name=row.name,
        revision=row.revision,
        tunnel_width_m=row.tunnel_width_m,
        buildings=maps.buildings(session, row.id),
        nodes=[NodeRead.model_validate(n, from_attributes=True) for n in row.nodes],
        tunnels=[TunnelRead.model_validate(t, from_attributes=True) for t in row.tunnels],
    )


@router.post("/map/tunnels/{tunnel_id}/close", response_model=TunnelRead)
def close_tunnel(
    tunnel_id: RowId, request: Request, _admin: AdminDep, session: SessionDep, now: NowDep
):
    """Closes a tunnel: no route is planned through it until it reopens."""
    tunnel = maps.set_tunnel_open(session=session, tunnel_id=tunnel_id, open_=False, now=now)
    request.app.state.map_cache.invalidate()
    return TunnelRead.model_validate(tunnel, from_attributes=True)


@router.post("/map/tunnels/{tunnel_id}/open", response_model=TunnelRead)
def open_tunnel(
    tunnel_id: RowId, request: Request, _admin: AdminDep, session: SessionDep, now: NowDep
):
    """Reopens a closed tunnel."""
    tunnel = maps.set_tunnel_open(session=session, tunnel_id=tunnel_id, open_=True, now=now)
    request.app.state.map_cache.invalidate()
    return TunnelRead.model_validate(tunnel, from_attributes=True)
