"""The tunnel map: importing a map file, reading the map in use, closing and opening tunnels."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from datetime import datetime
from typing import Any

from sqlalchemy.orm import Session

from server.domain.routing import Topology, TunnelEdge, build_topology
from server.models import NodeRow, TunnelMapRow, TunnelRow
from server.services import events
from server.services.errors import Invalid, NotFound
from server.store import maps as store
from server.store.maps import buildings, current_map_key

__all__ = ["MapCache", "MapView", "buildings", "current_map", "current_map_key", "import_map"]


def import_map(
    *, session: Session, data: dict[str, Any], now: datetime, source: str = "<map>"
) -> TunnelMapRow:
    """Validates a map in the shared format and stores it as the map in use."""
    from sim.tunnel_map import MapError, parse_map

    try:
        parsed = parse_map(data, source=source)
    except MapError as exc:
        first = exc.issues[0] if exc.issues else None
        raise Invalid(str(exc), field=first.element if first else None, code="bad_map") from exc
    row = store.add(session, _map_row(parsed, data, now), parsed.buildings())
    events.log(
        session,
        at=now,
        source="staff",
        kind="map_imported",
        data={"map_id": row.id, "name": row.name, "source": source},
    )
    session.commit()
    return row


def _map_row(parsed: Any, data: dict[str, Any], now: datetime) -> TunnelMapRow:
    """The rows of a validated map: the map, its nodes and its tunnels."""
    row = TunnelMapRow(
        name=parsed.name,
        revision=1,
        tunnel_width_m=parsed.tunnel_width_m,
        source=data,
        imported_at=now,
    )
    row.nodes = [
        NodeRow(name=n.name, kind=n.kind, building=n.building, x=n.x, y=n.y) for n in parsed.nodes
    ]
    row.tunnels = [
        TunnelRow(
            a=t.a,
            side_a=t.side_a,
            b=t.b,
            side_b=t.side_b,
            length_m=t.length_m,
            width_m=t.width_m,
            open=t.open,
        )
        for t in parsed.tunnels
    ]
    return row


def current_map(session: Session) -> TunnelMapRow:
    """The map in use, with its nodes and tunnels."""
    row = store.current_map_row(session)
    if row is None:
        raise NotFound("no tunnel map has been imported yet", code="no_map")
    return row


def topology_of(row: TunnelMapRow) -> Topology:
    """The routing graph of a stored map."""
    edges = [TunnelEdge(t.a, t.side_a, t.b, t.side_b, t.length_m, t.open) for t in row.tunnels]
    return build_topology({n.name: n.kind for n in row.nodes}, edges)


def set_tunnel_open(*, session: Session, tunnel_id: int, open_: bool, now: datetime) -> TunnelRow:
    """Closes or reopens a tunnel of the map in use; routes planned from now on follow it."""
    current = current_map(session)
    tunnel = next((t for t in current.tunnels if t.id == tunnel_id), None)
    if tunnel is None:
        raise NotFound(f"no tunnel {tunnel_id} in the map in use", field="tunnel_id")
    if tunnel.open != open_:
        tunnel.open = open_
        current.revision += 1
        events.log(
            session,
            at=now,
            source="staff",
            kind="tunnel_opened" if open_ else "tunnel_closed",
            data={
                "tunnel_id": tunnel.id,
                "a": tunnel.a,
                "b": tunnel.b,
                "revision": current.revision,
            },
        )
    session.commit()
    return tunnel


class MapView:
    """The map in use as decisions need it: routing graph and buildings, cached per revision."""

    def __init__(self, key: tuple[int, int], topology: Topology, buildings: dict[str, str]):
        self.key = key
        self.map_id = key[0]
        self.topology = topology
        self.buildings = buildings

    def node_of(self, building: str, field: str) -> str:
        """The dock node of a building, or an error naming the field."""
        node = self.buildings.get(building)
        if node is None:
            raise Invalid(f"unknown building {building!r}", field=field, code="unknown_building")
        return node

    def check_node(self, node: str, field: str) -> str:
        """The node itself if the map has it, else an error naming the field."""
        if node not in self.topology.nodes:
            raise Invalid(f"unknown beacon {node!r}", field=field, code="unknown_beacon")
        return node


class MapCache:
    """Keeps the routing view of the map in use, rebuilt when the map's revision changes."""

    def __init__(
        self, recheck_s: float = 1.0, monotonic: Callable[[], float] = time.monotonic
    ) -> None:
        self._view: MapView | None = None
        self._recheck_s = recheck_s  # how stale a view may be before the revision is re-read
        self._monotonic = monotonic
        self._checked_at = -math.inf

    def view(self, session: Session, stale_s: float | None = None) -> MapView:
        """The view of the current map (NotFound before any map is imported). A caller that
        must not wait for the revision's query (a beacon) may accept an older check (`stale_s`,
        more than the cache's own): others make the check meanwhile."""
        stale_s = self._recheck_s if stale_s is None else max(stale_s, self._recheck_s)
        if self._view is not None and self._monotonic() - self._checked_at < stale_s:
            return self._view
        key = current_map_key(session)
        self._checked_at = self._monotonic()
        if key is None:
            raise NotFound("no tunnel map has been imported yet", code="no_map")
        if self._view is None or self._view.key != key:
            row = current_map(session)
            self._view = MapView(
                (row.id, row.revision), topology_of(row), buildings(session, row.id)
            )
        return self._view

    def invalidate(self) -> None:
        """Forgets the view, so the next call re-reads the map (after a change made here)."""
        self._view, self._checked_at = None, -math.inf
