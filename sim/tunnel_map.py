"""The shared tunnel-map format (../shared/docs/map-format.md): parse, validate, write.

Stdlib only, so the dispatch server and the web pages import it without the simulator.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from sim.map_checks import check_map
from sim.map_model import (
    NODE_KINDS,
    OBSTACLE_SHAPES,
    OPPOSITE,
    SIDE_VECTORS,
    SIDES,
    MapError,
    MapIssue,
    Node,
    Obstacle,
    Tunnel,
    TunnelMap,
    path_length_m,
)
from sim.map_parse import MapDraft, read_map

__all__ = [
    "NODE_KINDS", "OBSTACLE_SHAPES", "OPPOSITE", "SIDE_VECTORS", "SIDES", "MapError", "MapIssue",
    "Node", "Obstacle", "Tunnel", "TunnelMap", "load_map", "map_to_dict", "parse_map",
    "path_length_m", "shipped_map_names", "shipped_map_path", "validate_map",
]

MAPS_DIR = Path(__file__).resolve().parent / "maps"


def validate_map(data: Any) -> list[MapIssue]:
    """Lists every problem in a map's JSON structure (empty when the map is sound)."""
    issues: list[MapIssue] = []
    draft = read_map(data, issues)
    if draft is not None:
        check_map(draft, issues)
    return issues


def parse_map(data: Any, source: str = "<map>") -> TunnelMap:
    """Builds a TunnelMap from a map's JSON structure; raises MapError listing all problems."""
    issues: list[MapIssue] = []
    draft = read_map(data, issues)
    positions = check_map(draft, issues) if draft is not None else {}
    if issues or draft is None:
        raise MapError(issues, source)
    return _build(draft, positions)


def _build(draft: MapDraft, positions: dict[str, tuple[float, float]]) -> TunnelMap:
    nodes = tuple(
        Node(n.name, n.kind, n.building, *positions[n.name]) for n in draft.nodes
    )
    return TunnelMap(
        name=draft.name,
        tunnel_width_m=draft.tunnel_width_m,
        nodes=nodes,
        tunnels=tuple(tunnel for _, tunnel in draft.tunnels),
        obstacles=tuple(obstacle for _, obstacle in draft.obstacles),
        notes=draft.notes,
    )


def load_map(path: str | Path) -> TunnelMap:
    """Reads and validates a map file; MapError names the file (and line:col for bad JSON)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise MapError([MapIssue("file", f"cannot read: {exc}")], str(path)) from exc
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        issue = MapIssue("file", f"invalid JSON: {exc.msg}")
        raise MapError([issue], f"{path}:{exc.lineno}:{exc.colno}") from exc
    return parse_map(data, source=str(path))


def map_to_dict(m: TunnelMap) -> dict[str, Any]:
    """The map as the JSON structure of the file format (parse_map gives it back)."""
    data: dict[str, Any] = {"name": m.name, "tunnel_width_m": m.tunnel_width_m}
    if m.notes:
        data["notes"] = m.notes
    data["nodes"] = [_node_dict(node) for node in m.nodes]
    data["tunnels"] = [_tunnel_dict(tunnel) for tunnel in m.tunnels]
    data["obstacles"] = [_obstacle_dict(obstacle) for obstacle in m.obstacles]
    return data


def _node_dict(node: Node) -> dict[str, Any]:
    data: dict[str, Any] = {"name": node.name, "kind": node.kind}
    if node.building is not None:
        data["building"] = node.building
    data.update(x=node.x, y=node.y)
    return data


def _tunnel_dict(tunnel: Tunnel) -> dict[str, Any]:
    data: dict[str, Any] = {"a": tunnel.a, "side_a": tunnel.side_a, "b": tunnel.b,
                            "side_b": tunnel.side_b, "length_m": tunnel.length_m}
    if tunnel.width_m is not None:
        data["width_m"] = tunnel.width_m
    if not tunnel.open:
        data["open"] = False
    if tunnel.via:
        data["via"] = [list(point) for point in tunnel.via]
    if tunnel.estimated:
        data["estimated"] = True
    return data


def _obstacle_dict(obstacle: Obstacle) -> dict[str, Any]:
    data: dict[str, Any] = {"near": obstacle.near, "dx_m": obstacle.dx_m,
                            "dy_m": obstacle.dy_m, "shape": obstacle.shape}
    if obstacle.radius_m is not None:
        data["radius_m"] = obstacle.radius_m
    if obstacle.size_m is not None:
        data["size_m"] = list(obstacle.size_m)
    if obstacle.yaw_deg:
        data["yaw_deg"] = obstacle.yaw_deg
    return data


def shipped_map_names() -> list[str]:
    """The names of the maps shipped in `sim/maps/` (without `.json`)."""
    return sorted(path.stem for path in MAPS_DIR.glob("*.json"))


def map_path(name: str | Path) -> Path:
    """What every command's `--map` means: a file as given, else the shipped map of that name."""
    path = Path(name)
    if path.exists():
        return path
    try:
        return shipped_map_path(str(name))
    except FileNotFoundError:
        return path


def shipped_map_path(name: str) -> Path:
    """The file of a shipped map, by name (`test-maze`, `carleton`; `.json` optional)."""
    path = MAPS_DIR / (name if name.endswith(".json") else f"{name}.json")
    if not path.is_file():
        shipped = ", ".join(shipped_map_names())
        raise FileNotFoundError(f"no shipped map {name!r}; shipped: {shipped}")
    return path
