"""The fleet as the 3D view knows it: a pure function from stream events to a fleet state."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

# The statuses a delivery ends in (protocol.md, "Delivery statuses"); any other one is open.
ENDED_STATUSES = frozenset({"delivered", "cancelled", "failed"})


@dataclass(frozen=True)
class RobotView:
    """One robot as the stream last reported it."""

    id: int
    name: str
    online: bool
    state: str  # offline | idle | busy
    layer: str | None = None
    battery: float | None = None  # 0..1
    docked: bool = False
    last_beacon: str | None = None
    home: str | None = None
    trip_id: str | None = None
    pose: tuple[float, float, float] | None = None  # [m, m, rad] east, north, yaw from east

    @classmethod
    def from_message(cls, data: Mapping[str, Any]) -> RobotView:
        """A robot from its `robot` event (or a row of `GET /api/v1/robots`)."""
        return cls(
            id=_required(data, "id", "robot"), name=_required(data, "name", "robot"),
            online=bool(data.get("online")), state=str(data.get("state", "offline")),
            layer=data.get("layer"), battery=data.get("battery"),
            docked=bool(data.get("docked")), last_beacon=data.get("last_beacon"),
            home=data.get("home"), trip_id=data.get("trip_id"),
            pose=_pose(data.get("pose")),
        )


@dataclass(frozen=True)
class DeliveryView:
    """One delivery as the stream last reported it."""

    id: int
    status: str
    pickup: str
    destination: str
    recipient: str = ""
    priority: str = "normal"
    robot_id: int | None = None

    @classmethod
    def from_message(cls, data: Mapping[str, Any]) -> DeliveryView:
        """A delivery from its `delivery` event (or a row of `GET /api/v1/deliveries`)."""
        return cls(
            id=_required(data, "id", "delivery"), status=_required(data, "status", "delivery"),
            pickup=str(data.get("pickup", "")), destination=str(data.get("destination", "")),
            recipient=str(data.get("recipient", "")),
            priority=str(data.get("priority", "normal")), robot_id=data.get("robot_id"),
        )

    @property
    def open(self) -> bool:
        """Whether the delivery is still under way."""
        return self.status not in ENDED_STATUSES


@dataclass(frozen=True)
class FleetState:
    """Robots by id, open deliveries by id, and whether the stream is connected."""

    robots: Mapping[int, RobotView] = field(default_factory=dict)
    deliveries: Mapping[int, DeliveryView] = field(default_factory=dict)
    connected: bool = False
    problem: str | None = None  # why the stream is down, when it is
    routes: Mapping[int, tuple[str, ...]] = field(default_factory=dict)  # robot id: its leg
    map_revision: int | None = None
    closed_tunnels: frozenset[str] = frozenset()  # labels such as `Loeb-Southam`

    def robots_by_name(self) -> list[RobotView]:
        """The robots, sorted by name."""
        return sorted(self.robots.values(), key=lambda robot: robot.name)

    def open_deliveries(self) -> list[DeliveryView]:
        """The open deliveries, oldest first."""
        return sorted(self.deliveries.values(), key=lambda delivery: delivery.id)


def apply_event(state: FleetState, kind: str, data: Mapping[str, Any]) -> FleetState:
    """The fleet after one stream event (`hello`, `robot`, `delivery`, `trip`; others change
    nothing)."""
    if kind == "hello":
        return replace(state, connected=True, problem=None)
    if kind == "robot":
        robot = RobotView.from_message(data)
        return replace(state, robots={**state.robots, robot.id: robot})
    if kind == "delivery":
        return replace(state, deliveries=_with_delivery(state.deliveries, data))
    if kind == "trip":
        return replace(state, routes=_with_route(state.routes, data))
    return state


def current_route(trip: Mapping[str, Any]) -> tuple[str, ...]:
    """The nodes of an active trip's current leg (the first not done); empty once it ends."""
    if trip.get("status") != "active":
        return ()
    for leg in trip.get("legs") or ():
        if leg.get("status") != "done":
            return tuple(leg.get("route") or ())
    return ()


def from_snapshot(
    state: FleetState, robots: Iterable[Mapping[str, Any]], deliveries: Iterable[Mapping[str, Any]]
) -> FleetState:
    """The fleet as the server's lists give it (robots, deliveries), keeping the connection and
    the routes of robots still on a trip (the server lists no trips)."""
    fleet = {row["id"]: RobotView.from_message(row) for row in robots}
    found = (DeliveryView.from_message(row) for row in deliveries)
    routes = {k: v for k, v in state.routes.items() if k in fleet and fleet[k].trip_id}
    return replace(state, robots=fleet, deliveries={d.id: d for d in found if d.open},
                   routes=routes)


def with_map(state: FleetState, api_map: Mapping[str, Any]) -> FleetState:
    """The fleet with the map's revision and closed tunnels (`GET /api/v1/map`)."""
    closed = frozenset(f"{t['a']}-{t['b']}" for t in api_map["tunnels"] if not t["open"])
    return replace(state, map_revision=api_map["revision"], closed_tunnels=closed)


def disconnected(state: FleetState, problem: str) -> FleetState:
    """The fleet as last seen, marked disconnected with the reason."""
    return replace(state, connected=False, problem=problem)


def _with_delivery(
    deliveries: Mapping[int, DeliveryView], data: Mapping[str, Any]
) -> dict[int, DeliveryView]:
    delivery = DeliveryView.from_message(data)
    kept = {k: v for k, v in deliveries.items() if k != delivery.id}
    if delivery.open:
        kept[delivery.id] = delivery
    return kept


def _pose(pose: Any) -> tuple[float, float, float] | None:
    if pose is None:
        return None
    try:
        return (float(pose["x"]), float(pose["y"]), float(pose.get("yaw", 0.0)))
    except (TypeError, KeyError, ValueError, AttributeError) as exc:
        raise ValueError(f"a robot event with a bad pose: {pose!r:.200}") from exc


def _with_route(
    routes: Mapping[int, tuple[str, ...]], trip: Mapping[str, Any]
) -> dict[int, tuple[str, ...]]:
    robot_id = _required(trip, "robot_id", "trip")
    kept = {k: v for k, v in routes.items() if k != robot_id}
    if route := current_route(trip):
        kept[robot_id] = route
    return kept


def _required(data: Mapping[str, Any], name: str, kind: str) -> Any:
    if not isinstance(data, Mapping) or data.get(name) is None:
        raise ValueError(f"a {kind} event without {name!r}: {data!r:.200}")
    return data[name]
