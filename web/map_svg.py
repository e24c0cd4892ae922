"""The tunnel map as the live map draws it: SVG coordinates from the map's metres.

The map's y runs north and SVG's runs down, so y is flipped. Sizes (labels, markers, the
margin that keeps the outermost labels inside) follow one drawing unit, a fixed share of the
map's extent, so a 20 m test maze and a 500 m campus look alike. Pure functions of the map.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from server.schemas import MapRead, RobotRead

UNITS_ACROSS = 45.0  # drawing units across the map's larger extent
MARGIN_UNITS = 5.0  # around the outermost nodes


@dataclass(frozen=True)
class Frame:
    """How map metres become SVG units: x shifted, y flipped and shifted."""

    min_x: float
    max_y: float
    width: float
    height: float

    @property
    def unit(self) -> float:
        """The drawing unit [m]: a label's size, a marker's."""
        return max(self.width, self.height, 10.0) / UNITS_ACROSS

    @property
    def margin(self) -> float:
        """The space around the outermost nodes [m]."""
        return round(MARGIN_UNITS * self.unit, 3)

    def point(self, x: float, y: float) -> tuple[float, float]:
        """The SVG point of a map position [m]."""
        return (round(x - self.min_x + self.margin, 2), round(self.max_y - y + self.margin, 2))

    @property
    def view_box(self) -> str:
        """The SVG `viewBox` holding the whole map and its margin."""
        return f"0 0 {self.width + 2 * self.margin:.2f} {self.height + 2 * self.margin:.2f}"

    def size(self, units: float) -> float:
        """A length of so many drawing units, rounded for the SVG."""
        return round(units * self.unit, 3)


@dataclass(frozen=True)
class TunnelDrawing:
    """One tunnel's polyline and whether it is open."""

    id: int
    a: str
    b: str
    open: bool
    points: str  # SVG `points`
    middle: tuple[float, float]


@dataclass
class MapDrawing:
    """Everything the map's SVG needs: the frame, the beacons and the tunnels."""

    frame: Frame
    nodes: list[dict] = field(default_factory=list)
    tunnels: list[TunnelDrawing] = field(default_factory=list)


def frame_of(map_read: MapRead) -> Frame:
    """The frame that fits every node of the map."""
    xs = [n.x for n in map_read.nodes] or [0.0]
    ys = [n.y for n in map_read.nodes] or [0.0]
    return Frame(min(xs), max(ys), max(xs) - min(xs), max(ys) - min(ys))


def drawing(map_read: MapRead, bends: dict[tuple[str, str], list[list[float]]]) -> MapDrawing:
    """The map's beacons and tunnels in SVG coordinates."""
    frame = frame_of(map_read)
    where = {n.name: (n.x, n.y) for n in map_read.nodes}
    result = MapDrawing(frame)
    docked = {n.building for n in map_read.nodes if n.kind == "destination"}
    for node in map_read.nodes:
        x, y = frame.point(node.x, node.y)
        result.nodes.append({"name": node.name, "kind": node.kind, "building": node.building,
                             "label": label_of(node, docked), "x": x, "y": y,
                             "right": node.x > frame.min_x + frame.width / 2})
    for tunnel in map_read.tunnels:
        path = [where[tunnel.a], *map(tuple, bends.get((tunnel.a, tunnel.b), [])), where[tunnel.b]]
        points = [frame.point(x, y) for x, y in path]
        result.tunnels.append(TunnelDrawing(
            tunnel.id, tunnel.a, tunnel.b, tunnel.open,
            " ".join(f"{x},{y}" for x, y in points), _middle(points),
        ))
    return result


def label_of(node, docked_buildings: set[str | None]) -> str | None:
    """A beacon's label: its building at the building's dock, else its own name; none for an
    intersection named after a building whose dock is labelled already."""
    if node.kind == "destination":
        return node.building or node.name
    return None if node.building in docked_buildings and node.building else node.name


def _middle(points: list[tuple[float, float]]) -> tuple[float, float]:
    """The point halfway along a polyline's middle segment (where its label goes)."""
    i = (len(points) - 1) // 2
    (x0, y0), (x1, y1) = points[i], points[i + 1]
    return (round((x0 + x1) / 2, 2), round((y0 + y1) / 2, 2))


def robot_position(robot: RobotRead, map_read: MapRead) -> tuple[float, float] | None:
    """Where a robot is, in map metres: its pose, else its last beacon, else unknown."""
    if robot.pose is not None:
        return (robot.pose.x, robot.pose.y)
    node = next((n for n in map_read.nodes if n.name == robot.last_beacon), None)
    return None if node is None else (node.x, node.y)
