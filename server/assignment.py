"""Which delivery goes to which robot (pure functions of plain data)."""

from __future__ import annotations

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
    """(delivery, robot) pairs: in queue order, each delivery to its nearest idle robot left."""
    taken: set[int] = set()
    pairs = []
    for delivery in queue_order(deliveries):
        best = _nearest(delivery, [r for r in robots if r.id not in taken], distance)
        if best is not None:
            taken.add(best)
            pairs.append((delivery.id, best))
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
    delivery: QueuedDelivery, robots: Sequence[IdleRobot], distance: Distance
) -> int | None:
    """The idle robot with the shortest route to the pickup (ties by id), or None."""
    reachable = [
        (d, r.id) for r in robots if (d := distance(r.location, delivery.pickup_node)) is not None
    ]
    return min(reachable)[1] if reachable else None
