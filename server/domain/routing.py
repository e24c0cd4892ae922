"""The tunnel network as a graph: shortest routes over open tunnels, and which side faces where."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import networkx as nx


@dataclass(frozen=True)
class TunnelEdge:
    """A tunnel as routing sees it: its ends, the side it leaves each, its length, open or not."""

    a: str
    side_a: str
    b: str
    side_b: str
    length_m: float
    open: bool = True


@dataclass
class Topology:
    """The map's nodes, the graph of its open tunnels, and which side of a node faces where."""

    nodes: dict[str, str]  # name -> kind
    graph: nx.Graph
    sides: dict[tuple[str, str], str] = field(default_factory=dict)  # (node, neighbour) -> side
    degree: dict[str, int] = field(default_factory=dict)  # tunnels at a node, open or closed
    _lengths: dict[str, dict[str, float]] = field(default_factory=dict, repr=False)

    def side_towards(self, node: str, neighbour: str) -> str | None:
        """The compass side of `node` whose tunnel leads to `neighbour`, if they are adjacent."""
        return self.sides.get((node, neighbour))

    def route(self, start: str, goal: str) -> list[str] | None:
        """The shortest route from `start` to `goal` over open tunnels, or None if there is none."""
        if start not in self.graph or goal not in self.graph:
            return None
        try:
            return nx.shortest_path(self.graph, start, goal, weight="length_m")
        except nx.NetworkXNoPath:
            return None

    def is_open(self, route: list[str]) -> bool:
        """Whether every tunnel along `route` is (still) open."""
        return all(self.graph.has_edge(u, v) for u, v in zip(route, route[1:], strict=False))

    def distance(self, start: str | None, goal: str) -> float | None:
        """The route length [m]; infinity from an unknown place; None if unreachable."""
        if goal not in self.graph:
            return None
        if start is None:
            return float("inf")
        return self._lengths_to(goal).get(start)

    def _lengths_to(self, goal: str) -> dict[str, float]:
        """Route lengths from every node to `goal` (tunnels are two-way), computed once."""
        if goal not in self._lengths:
            self._lengths[goal] = nx.single_source_dijkstra_path_length(
                self.graph, goal, weight="length_m"
            )
        return self._lengths[goal]


def build_topology(nodes: dict[str, str], tunnels: Iterable[TunnelEdge]) -> Topology:
    """Builds the routing graph (open tunnels only, weighted by length) and the side table."""
    graph = nx.Graph()
    graph.add_nodes_from(nodes)
    topology = Topology(nodes=dict(nodes), graph=graph, degree=dict.fromkeys(nodes, 0))
    for tunnel in tunnels:
        topology.sides[(tunnel.a, tunnel.b)] = tunnel.side_a
        topology.sides[(tunnel.b, tunnel.a)] = tunnel.side_b
        topology.degree[tunnel.a] = topology.degree.get(tunnel.a, 0) + 1
        topology.degree[tunnel.b] = topology.degree.get(tunnel.b, 0) + 1
        if tunnel.open:
            graph.add_edge(tunnel.a, tunnel.b, length_m=tunnel.length_m)
    return topology
