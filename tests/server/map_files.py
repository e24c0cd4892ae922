"""A map file's nodes and tunnels, and the map answer's, in one comparable form."""

from __future__ import annotations

import json

from sim.tunnel_map import shipped_map_path


def shipped(name: str) -> dict:
    return json.loads(shipped_map_path(name).read_text())


def file_nodes(data: dict) -> dict[str, tuple]:
    """Each node of a map file: (kind, building, x, y); an intersection may have no building."""
    return {n["name"]: (n["kind"], n.get("building"), n["x"], n["y"]) for n in data["nodes"]}


def file_tunnels(data: dict) -> set[tuple]:
    """Each tunnel of a map file: both ends with their sides, its length, width and openness."""
    width = data["tunnel_width_m"]
    return {
        (
            t["a"],
            t["side_a"],
            t["b"],
            t["side_b"],
            t["length_m"],
            t.get("width_m", width),
            t.get("open", True),
        )
        for t in data["tunnels"]
    }


def served_nodes(answer: dict) -> dict[str, tuple]:
    return {n["name"]: (n["kind"], n["building"], n["x"], n["y"]) for n in answer["nodes"]}


def served_tunnels(answer: dict) -> set[tuple]:
    width = answer["tunnel_width_m"]
    return {
        (t["a"], t["side_a"], t["b"], t["side_b"], t["length_m"], t["width_m"] or width, t["open"])
        for t in answer["tunnels"]
    }
