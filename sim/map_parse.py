"""Reads the raw JSON structure of a map file field by field, naming every bad field."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from sim.map_model import NODE_KINDS, OBSTACLE_SHAPES, SIDES, MapIssue, Obstacle, Tunnel


@dataclass
class NodeDraft:
    """A node as read from the file; its position may still be unknown."""

    label: str
    name: str
    kind: str
    building: str | None
    xy: tuple[float, float] | None


@dataclass
class MapDraft:
    """A map's elements read from the file, before the cross-element checks."""

    name: str = ""
    tunnel_width_m: float = 3.0
    notes: str = ""
    nodes: list[NodeDraft] = field(default_factory=list)
    tunnels: list[tuple[str, Tunnel]] = field(default_factory=list)
    obstacles: list[tuple[str, Obstacle]] = field(default_factory=list)


class _Fields:
    """Typed access to one JSON object's fields, recording an issue per bad field."""

    def __init__(self, raw: dict[str, Any], element: str, issues: list[MapIssue]) -> None:
        self.raw, self.element, self.issues = raw, element, issues
        self.ok = True

    def fail(self, message: str) -> None:
        """Records a problem with this element."""
        self.ok = False
        self.issues.append(MapIssue(self.element, message))

    def text(self, key: str, required: bool = True) -> str | None:
        """A non-empty string field (None if missing and optional, or bad)."""
        value = self.raw.get(key)
        if value is None and not required:
            return None
        if not isinstance(value, str) or not value.strip():
            self.fail(f"field '{key}' must be a non-empty string, not {value!r}")
            return None
        return value

    def choice(self, key: str, options: tuple[str, ...]) -> str | None:
        """A field that must be one of `options`."""
        value = self.raw.get(key)
        if value not in options:
            self.fail(f"field '{key}' must be one of {', '.join(options)}, not {value!r}")
            return None
        return value

    def number(self, key: str, required: bool = True, positive: bool = False) -> float | None:
        """A finite number field, optionally required to be positive."""
        value = self.raw.get(key)
        if value is None and not required:
            return None
        if not _is_number(value) or (positive and value <= 0):
            kind = "a positive number" if positive else "a number"
            self.fail(f"field '{key}' must be {kind}, not {value!r}")
            return None
        return float(value)

    def flag(self, key: str, default: bool) -> bool:
        """A true/false field with a default."""
        value = self.raw.get(key, default)
        if not isinstance(value, bool):
            self.fail(f"field '{key}' must be true or false, not {value!r}")
            return default
        return value

    def points(self, key: str) -> tuple[tuple[float, float], ...]:
        """A list of [x, y] points (empty if missing)."""
        value = self.raw.get(key, [])
        if not isinstance(value, list) or not all(_is_pair(p) for p in value):
            self.fail(f"field '{key}' must be a list of [x, y] points, not {value!r}")
            return ()
        return tuple((float(x), float(y)) for x, y in value)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _is_pair(value: Any) -> bool:
    return isinstance(value, list | tuple) and len(value) == 2 and all(map(_is_number, value))


def read_map(data: Any, issues: list[MapIssue]) -> MapDraft | None:
    """Reads a map's top level and each element; returns None if it is not a map at all."""
    if not isinstance(data, dict):
        issues.append(MapIssue("map", f"must be a JSON object, not {type(data).__name__}"))
        return None
    top = _Fields(data, "map", issues)
    draft = MapDraft(name=top.text("name") or "")
    width = top.number("tunnel_width_m", required=False, positive=True)
    draft.tunnel_width_m = 3.0 if width is None else width
    notes = data.get("notes", "")
    draft.notes = notes if isinstance(notes, str) else ""
    if not isinstance(notes, str):
        top.fail(f"field 'notes' must be a string, not {notes!r}")
    draft.nodes = _read_list(data, "nodes", issues, _read_node, required=True)
    draft.tunnels = _read_list(data, "tunnels", issues, _read_tunnel, required=True)
    draft.obstacles = _read_list(data, "obstacles", issues, _read_obstacle, required=False)
    return draft


def _read_list(data, key, issues, reader, required):
    items = data.get(key)
    if items is None and not required:
        return []
    if not isinstance(items, list):
        issues.append(MapIssue("map", f"field '{key}' must be a list, not {items!r}"))
        return []
    found = []
    for index, raw in enumerate(items):
        element = f"{key}[{index}]"
        if not isinstance(raw, dict):
            issues.append(MapIssue(element, f"must be a JSON object, not {raw!r}"))
            continue
        item = reader(raw, element, issues)
        if item is not None:
            found.append(item)
    return found


def _read_node(raw: dict, element: str, issues: list[MapIssue]) -> NodeDraft | None:
    name = raw.get("name")
    fields = _Fields(raw, f"{element} ({name})" if isinstance(name, str) else element, issues)
    name, kind = fields.text("name"), fields.choice("kind", NODE_KINDS)
    building = fields.text("building", required=(kind == "destination"))
    x, y = fields.number("x", required=False), fields.number("y", required=False)
    if (x is None) != (y is None) and fields.ok:
        fields.fail("give both 'x' and 'y', or neither")
    if not fields.ok:
        return None
    xy = None if x is None or y is None else (x, y)
    return NodeDraft(fields.element, name, kind, building, xy)


def _read_tunnel(raw: dict, element: str, issues: list[MapIssue]) -> tuple[str, Tunnel] | None:
    label = f"{element} ({raw.get('a')}-{raw.get('b')})"
    fields = _Fields(raw, label, issues)
    a, b = fields.text("a"), fields.text("b")
    side_a, side_b = fields.choice("side_a", SIDES), fields.choice("side_b", SIDES)
    length_m = fields.number("length_m", positive=True)
    width_m = fields.number("width_m", required=False, positive=True)
    is_open, estimated = fields.flag("open", True), fields.flag("estimated", False)
    via = fields.points("via")
    if not fields.ok:
        return None
    tunnel = Tunnel(a, side_a, b, side_b, length_m, width_m, is_open, via, estimated)
    return label, tunnel


def _read_obstacle(raw: dict, element: str, issues: list[MapIssue]) -> tuple[str, Obstacle] | None:
    label = f"{element} (near {raw.get('near')})"
    fields = _Fields(raw, label, issues)
    near, shape = fields.text("near"), fields.choice("shape", OBSTACLE_SHAPES)
    dx_m, dy_m = fields.number("dx_m"), fields.number("dy_m")
    yaw_deg = fields.number("yaw_deg", required=False) or 0.0
    radius_m = fields.number("radius_m", required=shape == "cylinder", positive=True)
    size_m = None
    if shape == "box":
        size = raw.get("size_m")
        if not _is_pair(size) or min(size) <= 0:
            fields.fail(f"field 'size_m' must be [width, depth] in metres, both > 0, not {size!r}")
        else:
            size_m = (float(size[0]), float(size[1]))
    if not fields.ok:
        return None
    return label, Obstacle(near, dx_m, dy_m, shape, radius_m, size_m, yaw_deg)
