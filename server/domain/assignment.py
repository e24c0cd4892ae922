"""Which delivery goes to which robot (pure functions of plain data)."""

from __future__ import annotations

from collections import defaultdict, deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from datetime import datetime

from server.domain.docks import PickupRule


@dataclass(frozen=True)
class QueuedDelivery:
    """A delivery waiting for a robot: its priority, age and pickup node."""

    id: int
    urgent: bool
    created_at: datetime
    pickup_node: str


@dataclass(frozen=True)
class IdleRobot:
    """A robot free to take a trip, and the node it is at (None if unknown)."""

    id: int
    location: str | None


Distance = Callable[[str | None, str], float | None]


def queue_order(deliveries: Iterable[QueuedDelivery]) -> list[QueuedDelivery]:
    """Urgent before normal, then oldest first (ties by id)."""
    return sorted(deliveries, key=lambda d: (not d.urgent, d.created_at, d.id))


def match(
    deliveries: Sequence[QueuedDelivery],
    robots: Sequence[IdleRobot],
    distance: Distance,
    docks: PickupRule | None = None,
) -> list[tuple[int, int]]:
    """(delivery, robot) pairs: in queue order, each delivery to its nearest idle robot left
    (ties by id) among those the dock rule lets head for its pickup (`server/domain/docks.py`).
    Robots are grouped by where they are, so each delivery costs one distance per place,
    however many robots wait there."""
    places: dict[str | None, deque[int]] = defaultdict(deque)
    for robot in sorted(robots, key=lambda r: r.id):
        places[robot.location].append(robot.id)
    pairs = []
    for delivery in queue_order(deliveries):
        allowed = docks.allowed(delivery.pickup_node) if docks is not None else None
        best = _nearest(delivery, _only(places, allowed), distance)
        if best is not None:
            places[best[1]].remove(best[0])
            pairs.append((delivery.id, best[0]))
            if docks is not None:
                docks.take(delivery.pickup_node, best[0])
    return pairs


def _only(
    places: dict[str | None, deque[int]], allowed: set[int] | None
) -> dict[str | None, deque[int]]:
    """The places with only the allowed robots in them (all of them when `allowed` is None)."""
    if allowed is None:
        return places
    return {place: deque(i for i in ids if i in allowed) for place, ids in places.items()}


def choose_delivery(
    asking: int,
    deliveries: Sequence[QueuedDelivery],
    robots: Sequence[IdleRobot],
    distance: Distance,
    docks: PickupRule | None = None,
) -> int | None:
    """The asking robot's delivery in that matching, if it has one."""
    pairs = match(deliveries, robots, distance, docks)
    return next((d for d, r in pairs if r == asking), None)


def _nearest(
    delivery: QueuedDelivery, places: dict[str | None, deque[int]], distance: Distance
) -> tuple[int, str | None] | None:
    """The idle robot with the shortest route to the pickup (ties by id) and its place, or
    None: at each place, the robot with the lowest id left."""
    reachable = [
        (d, ids[0], place)
        for place, ids in places.items()
        if ids and (d := distance(place, delivery.pickup_node)) is not None
    ]
    if not reachable:
        return None
    _distance, robot, place = min(reachable)
    return robot, place
