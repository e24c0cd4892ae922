"""Cross-element checks of a map: references, sides, positions, lengths, crossings, reach."""

from __future__ import annotations

import math
from collections import deque
from itertools import combinations

from sim.map_model import SIDE_VECTORS, MapIssue, Tunnel, path_length_m
from sim.map_parse import MapDraft

Point = tuple[float, float]
SIDE_TOLERANCE_DEG = 45.0  # a tunnel leaves on the compass side nearest its first segment
LENGTH_TOLERANCE = 0.01  # relative


def check_map(draft: MapDraft, issues: list[MapIssue]) -> dict[str, Point]:
    """Checks everything between elements; returns each reachable node's position."""
    nodes = _unique_nodes(draft, issues)
    tunnels = _known_tunnels(draft, nodes, issues)
    _check_sides(tunnels, issues)
    _check_dead_ends(draft, tunnels, issues)
    _check_obstacles(draft, nodes, issues)
    if not draft.nodes:
        issues.append(MapIssue("map", "field 'nodes' lists no node"))
        return {}
    positions = _walk_positions(draft, tunnels, issues)
    _check_reach(draft, tunnels, issues)
    _check_geometry(draft, tunnels, positions, issues)
    return positions


def _unique_nodes(draft: MapDraft, issues: list[MapIssue]) -> dict[str, str]:
    seen: dict[str, str] = {}
    for node in draft.nodes:
        if node.name in seen:
            issues.append(MapIssue(node.label, f"duplicate name (also {seen[node.name]})"))
        else:
            seen[node.name] = node.label
    return seen


def _known_tunnels(draft, nodes, issues) -> list[tuple[str, Tunnel]]:
    known = []
    for label, tunnel in draft.tunnels:
        missing = [(k, n) for k, n in (("a", tunnel.a), ("b", tunnel.b)) if n not in nodes]
        for key, name in missing:
            issues.append(MapIssue(label, f"field '{key}': unknown node {name!r}"))
        if tunnel.a == tunnel.b:
            issues.append(MapIssue(label, f"joins node {tunnel.a!r} to itself"))
        elif not missing:
            known.append((label, tunnel))
    return known


def _check_sides(tunnels, issues) -> None:
    taken: dict[tuple[str, str], str] = {}
    for label, tunnel in tunnels:
        for node, side in ((tunnel.a, tunnel.side_a), (tunnel.b, tunnel.side_b)):
            if (node, side) in taken:
                other = taken[(node, side)]
                issues.append(MapIssue(label, f"second tunnel on the {side} side of {node} "
                                              f"(also {other})"))
            else:
                taken[(node, side)] = label


def _check_dead_ends(draft, tunnels, issues) -> None:
    degree = {node.name: 0 for node in draft.nodes}
    for _, tunnel in tunnels:
        degree[tunnel.a] += 1
        degree[tunnel.b] += 1
    docks: dict[str, str] = {}
    for node in draft.nodes:
        if node.kind != "destination":
            continue
        if degree[node.name] != 1:
            issues.append(MapIssue(node.label, "a destination must end exactly one (dead-end) "
                                               f"tunnel; it has {degree[node.name]}"))
        if node.building in docks:
            issues.append(MapIssue(node.label, f"building {node.building!r} already has a "
                                               f"destination ({docks[node.building]})"))
        docks.setdefault(node.building, node.label)


def _check_obstacles(draft, nodes, issues) -> None:
    for label, obstacle in draft.obstacles:
        if obstacle.near not in nodes:
            issues.append(MapIssue(label, f"field 'near': unknown node {obstacle.near!r}"))


def _adjacency(tunnels) -> dict[str, list[Tunnel]]:
    table: dict[str, list[Tunnel]] = {}
    for _, tunnel in tunnels:
        table.setdefault(tunnel.a, []).append(tunnel)
        table.setdefault(tunnel.b, []).append(tunnel)
    return table


def _check_reach(draft, tunnels, issues) -> None:
    adjacency, first = _adjacency(tunnels), draft.nodes[0].name
    reached, queue = {first}, deque([first])
    while queue:
        here = queue.popleft()
        for there in (tunnel.other(here) for tunnel in adjacency.get(here, [])):
            if there not in reached:
                reached.add(there)
                queue.append(there)
    for node in draft.nodes:
        if node.name not in reached:
            issues.append(MapIssue(node.label, f"unreachable: no tunnel path from {first}"))


def _walk_positions(draft, tunnels, issues) -> dict[str, Point]:
    positions = {n.name: n.xy for n in draft.nodes if n.xy is not None}
    first = draft.nodes[0]
    positions.setdefault(first.name, (0.0, 0.0))
    adjacency, queue = _adjacency(tunnels), deque([first.name])
    done = set()
    while queue:
        here = queue.popleft()
        if here in done:
            continue
        done.add(here)
        for tunnel in adjacency.get(here, []):
            there = tunnel.other(here)
            if there not in positions:
                positions[there] = _far_end(tunnel, here, positions[here])
            queue.append(there)
    return positions


def _far_end(tunnel: Tunnel, here: str, start: Point) -> Point:
    """Where the far end lies, from `here` along the tunnel's bends and length."""
    forward = here == tunnel.a
    bends = list(tunnel.via) if forward else list(reversed(tunnel.via))
    if not bends:
        dx, dy = SIDE_VECTORS[tunnel.side_at(here)]
        return (start[0] + dx * tunnel.length_m, start[1] + dy * tunnel.length_m)
    rest_m = max(tunnel.length_m - path_length_m([start, *bends]), 0.0)
    dx, dy = SIDE_VECTORS[tunnel.side_b if forward else tunnel.side_a]
    return (bends[-1][0] - dx * rest_m, bends[-1][1] - dy * rest_m)


def _check_geometry(draft, tunnels, positions, issues) -> None:
    placed = [(label, t) for label, t in tunnels if t.a in positions and t.b in positions]
    paths = {label: [positions[t.a], *t.via, positions[t.b]] for label, t in placed}
    for label, tunnel in placed:
        _check_tunnel_shape(label, tunnel, paths[label], issues)
    width = {label: t.width_m or draft.tunnel_width_m for label, t in placed}
    for label, tunnel in placed:
        if tunnel.length_m < width[label]:
            issues.append(MapIssue(label, f"field 'length_m': {tunnel.length_m:g} m is shorter "
                                          f"than the tunnel is wide ({width[label]:g} m)"))
    _check_node_spacing(draft, positions, issues)
    for (la, ta), (lb, tb) in combinations(placed, 2):
        _check_pair(la, ta, lb, tb, paths, (width[la] + width[lb]) / 2, issues)
    for label, tunnel in placed:
        for node in draft.nodes:
            if node.name in (tunnel.a, tunnel.b) or node.name not in positions:
                continue
            if _point_path_distance(positions[node.name], paths[label]) < width[label]:
                issues.append(MapIssue(label, f"passes through node {node.name}"))


def _check_node_spacing(draft, positions, issues) -> None:
    placed = [n for n in draft.nodes if n.name in positions]
    for a, b in combinations(placed, 2):
        gap_m = math.dist(positions[a.name], positions[b.name])
        if gap_m < draft.tunnel_width_m:
            issues.append(MapIssue(b.label, f"overlaps node {a.name} ({gap_m:.2f} m apart, "
                                            f"less than a tunnel width)"))


def _check_tunnel_shape(label: str, tunnel: Tunnel, path: list[Point], issues) -> None:
    if any(math.dist(p, q) < 1e-9 for p, q in zip(path, path[1:], strict=False)):
        issues.append(MapIssue(label, "has a segment of zero length (repeated point)"))
        return
    ends = ((tunnel.a, "side_a", tunnel.side_a, path[0], path[1]),
            (tunnel.b, "side_b", tunnel.side_b, path[-1], path[-2]))
    for node, key, side, origin, towards in ends:
        if _angle_off_deg(side, origin, towards) >= SIDE_TOLERANCE_DEG:
            issues.append(MapIssue(label, f"field '{key}': the tunnel does not leave {node} "
                                          f"on its {side} side, by the positions"))
    actual_m = path_length_m(path)
    if abs(actual_m - tunnel.length_m) > LENGTH_TOLERANCE * tunnel.length_m:
        issues.append(MapIssue(label, f"field 'length_m': {tunnel.length_m:g} m disagrees with "
                                      f"the positions ({actual_m:.2f} m along the path)"))


def _angle_off_deg(side: str, origin: Point, towards: Point) -> float:
    sx, sy = SIDE_VECTORS[side]
    dx, dy = towards[0] - origin[0], towards[1] - origin[1]
    cosine = (sx * dx + sy * dy) / math.hypot(dx, dy)
    return math.degrees(math.acos(max(-1.0, min(1.0, cosine))))


def _check_pair(la, ta, lb, tb, paths, clearance_m, issues) -> None:
    shared = {ta.a, ta.b} & {tb.a, tb.b}
    pa, pb = paths[la], paths[lb]
    ends = ({pa[0]} if ta.a in shared else set()) | ({pa[-1]} if ta.b in shared else set())
    if any(_crossing(s, t, ends) for s in _segments(pa) for t in _segments(pb)):
        issues.append(MapIssue(la, f"crosses {lb}"))
        return
    if shared:  # away from the node they share, they must keep a tunnel width apart
        pa, pb = _away_from(pa, ends, 2 * clearance_m), _away_from(pb, ends, 2 * clearance_m)
        if not pa or not pb:
            return
    if _path_distance(pa, pb) < clearance_m:
        issues.append(MapIssue(la, f"overlaps {lb} (centre lines {_path_distance(pa, pb):.2f} m "
                                   f"apart, less than a tunnel width)"))


def _away_from(path: list[Point], ends: set[Point], cut_m: float) -> list[Point]:
    """The path without its first (or last) `cut_m` metres at the ends in `ends`."""
    if path[0] in ends:
        path = _cut_start(path, cut_m)
    if path and path[-1] in ends:
        path = _cut_start(path[::-1], cut_m)[::-1]
    return path


def _cut_start(path: list[Point], cut_m: float) -> list[Point]:
    for k, (p, q) in enumerate(zip(path, path[1:], strict=False)):
        length = math.dist(p, q)
        if cut_m < length:
            f = cut_m / length
            return [(p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1])), *path[k + 1 :]]
        cut_m -= length
    return []


def _segments(path: list[Point]) -> list[tuple[Point, Point]]:
    return list(zip(path, path[1:], strict=False))


def _cross(o: Point, p: Point, q: Point) -> float:
    return (p[0] - o[0]) * (q[1] - o[1]) - (p[1] - o[1]) * (q[0] - o[0])


def _crossing(s, t, allowed: set[Point]) -> bool:
    """True when segments s and t touch anywhere other than at an allowed shared point."""
    (p1, p2), (q1, q2) = s, t
    d1, d2 = _cross(q1, q2, p1), _cross(q1, q2, p2)
    d3, d4 = _cross(p1, p2, q1), _cross(p1, p2, q2)
    if (d1 > 0) != (d2 > 0) and (d3 > 0) != (d4 > 0) and 0 not in (d1, d2, d3, d4):
        return True
    touching = [p for p, q, r in ((p1, q1, q2), (p2, q1, q2), (q1, p1, p2), (q2, p1, p2))
                if _segment_distance(p, q, r) < 1e-9]
    return any(min((math.dist(p, a) for a in allowed), default=1.0) > 1e-6 for p in touching)


def _segment_distance(p: Point, a: Point, b: Point) -> float:
    ax, ay, bx, by = a[0], a[1], b[0], b[1]
    length2 = (bx - ax) ** 2 + (by - ay) ** 2
    t = 0.0 if length2 == 0 else ((p[0] - ax) * (bx - ax) + (p[1] - ay) * (by - ay)) / length2
    t = max(0.0, min(1.0, t))
    return math.dist(p, (ax + t * (bx - ax), ay + t * (by - ay)))


def _point_path_distance(p: Point, path: list[Point]) -> float:
    return min(_segment_distance(p, a, b) for a, b in _segments(path))


def _path_distance(pa: list[Point], pb: list[Point]) -> float:
    """The smallest distance between two polylines that do not cross."""
    ends = [_point_path_distance(p, pb) for p in pa] + [_point_path_distance(q, pa) for q in pb]
    return min(ends)
