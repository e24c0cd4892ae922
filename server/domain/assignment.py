"""Which delivery goes to which robot (pure functions of plain data)."""

from __future__ import annotations

from collections import defaultdict, deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from datetime import datetime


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
    deliveries: Sequence[QueuedDelivery], robots: Sequence[IdleRobot], distance: Distance
) -> list[tuple[int, int]]:
    """(delivery, robot) pairs: in queue order, each delivery to its nearest idle robot left
    (ties by id). Robots are grouped by where they are, so each delivery costs one distance
    per place, however many robots wait there."""
    places: dict[str | None, deque[int]] = defaultdict(deque)
    for robot in sorted(robots, key=lambda r: r.id):
        places[robot.location].append(robot.id)
    pairs = []
    for delivery in queue_order(deliveries):
        best = _nearest(delivery, places, distance)
        if best is not None:
            places[best[1]].popleft()
            pairs.append((delivery.id, best[0]))
    return pairs


def choose_delivery(
    asking: int,
    deliveries: Sequence[QueuedDelivery],
    robots: Sequence[IdleRobot],
    distance: Distance,
) -> int | None:
    """The asking robot's delivery in that matching, if it has one."""
    return next((d for d, r in match(deliveries, robots, distance) if r == asking), None)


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
