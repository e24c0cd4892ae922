"""The map the view draws: the server's map, with the shapes of its map file when one matches."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from sim.tunnel_map import (
    MapError,
    Node,
    Tunnel,
    TunnelMap,
    load_map,
    shipped_map_names,
    shipped_map_path,
)
from web.view3d.api import ViewError

TunnelKey = tuple[str, str, str, str]


def campus_map(api_map: dict[str, Any], map_file: str | Path | None = None) -> TunnelMap:
    """The map to draw: the file's bends and obstacles with the server's open and closed
    tunnels; the server's tunnels drawn straight when there is no matching file."""
    shapes = _shapes(api_map, map_file)
    if shapes is None:
        return straight_map(api_map)
    return with_open_states(shapes, _open_states(api_map))


def straight_map(api_map: dict[str, Any]) -> TunnelMap:
    """The server's map (`GET /api/v1/map`) as a TunnelMap with straight tunnels."""
    nodes = tuple(
        Node(n["name"], n["kind"], n.get("building"), float(n["x"]), float(n["y"]))
        for n in api_map["nodes"]
    )
    tunnels = tuple(
        Tunnel(t["a"], t["side_a"], t["b"], t["side_b"], float(t["length_m"]),
               t.get("width_m"), bool(t.get("open", True)))
        for t in api_map["tunnels"]
    )
    return TunnelMap(api_map["name"], float(api_map["tunnel_width_m"]), nodes, tunnels)


def with_open_states(m: TunnelMap, open_states: dict[TunnelKey, bool]) -> TunnelMap:
    """The map with each tunnel open or closed as the server has it."""
    tunnels = tuple(replace(t, open=open_states.get(_key(t), t.open)) for t in m.tunnels)
    return replace(m, tunnels=tunnels)


def _shapes(api_map: dict[str, Any], map_file: str | Path | None) -> TunnelMap | None:
    """The map file giving the shapes: the one named, else the shipped map of the same name."""
    if map_file is None:
        if api_map["name"] not in shipped_map_names():
            return None
        shapes = load_map(shipped_map_path(api_map["name"]))
        return shapes if _same_network(shapes, api_map) else None
    try:
        shapes = load_map(map_file)
    except MapError as exc:
        raise ViewError(str(exc)) from exc
    if not _same_network(shapes, api_map):
        raise ViewError(f"{map_file}: not the server's map {api_map['name']!r} "
                        "(its nodes or tunnels differ)")
    return shapes


def _same_network(m: TunnelMap, api_map: dict[str, Any]) -> bool:
    nodes = {n["name"] for n in api_map["nodes"]}
    return nodes == {n.name for n in m.nodes} and set(_open_states(api_map)) == {
        _key(t) for t in m.tunnels
    }


def _open_states(api_map: dict[str, Any]) -> dict[TunnelKey, bool]:
    return {(t["a"], t["side_a"], t["b"], t["side_b"]): bool(t["open"]) for t in api_map["tunnels"]}


def _key(t: Tunnel) -> TunnelKey:
    return (t.a, t.side_a, t.b, t.side_b)
