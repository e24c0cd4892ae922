"""The tunnel maps: the map in use, its buildings, its tunnels."""

from __future__ import annotations

from sqlalchemy import select
from sqlalchemy.orm import Session, selectinload

from server.models import Building, TunnelMapRow


def add(session: Session, row: TunnelMapRow, buildings: dict[str, str]) -> TunnelMapRow:
    """Stores a map with its nodes, tunnels and buildings (name -> dock node)."""
    session.add(row)
    session.flush()
    session.add_all(
        Building(map_id=row.id, name=name, node=node) for name, node in buildings.items()
    )
    return row


def current_map_key(session: Session) -> tuple[int, int] | None:
    """The (id, revision) of the map in use, or None before any map is imported."""
    row = session.execute(
        select(TunnelMapRow.id, TunnelMapRow.revision).order_by(TunnelMapRow.id.desc()).limit(1)
    ).first()
    return None if row is None else (row[0], row[1])


def current_map_row(session: Session) -> TunnelMapRow | None:
    """The map in use, with its nodes and tunnels (None before any map is imported)."""
    return session.scalars(
        select(TunnelMapRow)
        .options(selectinload(TunnelMapRow.nodes), selectinload(TunnelMapRow.tunnels))
        .order_by(TunnelMapRow.id.desc())
        .limit(1)
    ).first()


def buildings(session: Session, map_id: int) -> dict[str, str]:
    """Building name -> dock node, for one map."""
    rows = session.execute(select(Building.name, Building.node).where(Building.map_id == map_id))
    return {name: node for name, node in rows}
