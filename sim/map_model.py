"""The tunnel map's data types: nodes, tunnels, obstacles and the errors a bad file raises.

Stdlib only: the dispatch server and the web pages import this without the rest of `sim/`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

SIDES = ("north", "east", "south", "west")
SIDE_VECTORS = {"north": (0.0, 1.0), "east": (1.0, 0.0), "south": (0.0, -1.0), "west": (-1.0, 0.0)}
OPPOSITE = {"north": "south", "south": "north", "east": "west", "west": "east"}
NODE_KINDS = ("intersection", "destination")
OBSTACLE_SHAPES = ("cylinder", "box")


@dataclass(frozen=True)
class Node:
    """A beacon: an intersection, or a destination (a building's dock at a dead end)."""

    name: str
    kind: str  # "intersection" | "destination"
    building: str | None
    x: float  # [m] east
    y: float  # [m] north

    @property
    def position(self) -> tuple[float, float]:
        """The node's (x, y) in metres."""
        return (self.x, self.y)


@dataclass(frozen=True)
class Tunnel:
    """A tunnel leaving node `a` on `side_a` and reaching node `b` on `side_b`."""

    a: str
    side_a: str
    b: str
    side_b: str
    length_m: float
    width_m: float | None = None
    open: bool = True
    via: tuple[tuple[float, float], ...] = ()
    estimated: bool = False

    @property
    def label(self) -> str:
        """A short name for messages, such as `I1-B9`."""
        return f"{self.a}-{self.b}"

    def other(self, node: str) -> str:
        """The node at the far end from `node`."""
        return self.b if node == self.a else self.a

    def side_at(self, node: str) -> str:
        """The compass side of `node` on which this tunnel leaves it."""
        return self.side_a if node == self.a else self.side_b


@dataclass(frozen=True)
class Obstacle:
    """A cylinder or a box placed at an offset from a node."""

    near: str
    dx_m: float
    dy_m: float
    shape: str  # "cylinder" | "box"
    radius_m: float | None = None
    size_m: tuple[float, float] | None = None  # [m] (width along x, depth along y) before yaw
    yaw_deg: float = 0.0


@dataclass(frozen=True)
class MapIssue:
    """One problem in a map file: the element it concerns and what is wrong."""

    element: str
    message: str

    def __str__(self) -> str:
        return f"{self.element}: {self.message}"


class MapError(ValueError):
    """A map file that cannot be used; `issues` lists every problem found."""

    def __init__(self, issues: list[MapIssue], source: str = "<map>") -> None:
        self.issues = list(issues)
        self.source = source
        super().__init__(str(self))

    def __str__(self) -> str:
        return "\n".join(f"{self.source}: {issue}" for issue in self.issues)


@dataclass(frozen=True)
class TunnelMap:
    """A validated tunnel network with every node's position known."""

    name: str
    tunnel_width_m: float
    nodes: tuple[Node, ...]
    tunnels: tuple[Tunnel, ...]
    obstacles: tuple[Obstacle, ...] = ()
    notes: str = ""

    @cached_property
    def _by_name(self) -> dict[str, Node]:
        return {node.name: node for node in self.nodes}

    @cached_property
    def _by_side(self) -> dict[tuple[str, str], Tunnel]:
        table: dict[tuple[str, str], Tunnel] = {}
        for tunnel in self.tunnels:
            table[(tunnel.a, tunnel.side_a)] = tunnel
            table[(tunnel.b, tunnel.side_b)] = tunnel
        return table

    def node(self, name: str) -> Node:
        """The node called `name` (KeyError if there is none)."""
        try:
            return self._by_name[name]
        except KeyError:
            raise KeyError(f"no node {name!r} in map {self.name!r}") from None

    def buildings(self) -> dict[str, str]:
        """Building name -> the node to route to: its dock (destination) when it has one."""
        table: dict[str, str] = {}
        for node in sorted(self.nodes, key=lambda n: n.kind != "destination"):
            if node.building is not None:
                table.setdefault(node.building, node.name)
        return table

    def tunnel_on(self, node: str, side: str) -> Tunnel | None:
        """The tunnel leaving `node` on compass `side`, or None."""
        return self._by_side.get((node, side))

    def tunnels_at(self, node: str) -> list[Tunnel]:
        """The tunnels leaving `node`, in the order north, east, south, west."""
        found = (self.tunnel_on(node, side) for side in SIDES)
        return [tunnel for tunnel in found if tunnel is not None]

    def side_towards(self, node: str, neighbour: str) -> str:
        """The compass side of `node` on which the tunnel to `neighbour` leaves."""
        for tunnel in self.tunnels_at(node):
            if tunnel.other(node) == neighbour:
                return tunnel.side_at(node)
        raise KeyError(f"no tunnel joins {node!r} and {neighbour!r}")

    def neighbours(self, node: str) -> list[str]:
        """The nodes one tunnel away from `node`, in side order (north, east, south, west)."""
        return [tunnel.other(node) for tunnel in self.tunnels_at(node)]

    def width_of(self, tunnel: Tunnel) -> float:
        """The tunnel's width in metres (its own, or the map's default)."""
        return self.tunnel_width_m if tunnel.width_m is None else tunnel.width_m

    def path_of(self, tunnel: Tunnel) -> list[tuple[float, float]]:
        """The tunnel's centre line from `a` through its bends to `b`."""
        return [self.node(tunnel.a).position, *tunnel.via, self.node(tunnel.b).position]


def path_length_m(points: list[tuple[float, float]]) -> float:
    """The length of a polyline in metres."""
    return sum(math.dist(p, q) for p, q in zip(points, points[1:], strict=False))
