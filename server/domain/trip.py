"""A trip's legs as plain data: which leg is current, which are under way, when a dwell is over."""

from __future__ import annotations

from datetime import datetime, timedelta
from typing import Any, Protocol

UNDER_WAY = ("active", "docking")  # a leg the robot is driving (or docking at its end)
DONE_OR_PENDING = ("pending", "done")


class LegLike(Protocol):
    """What the rules read of a leg (an ORM row or a plain object)."""

    kind: str
    status: str
    to_node: str
    route: list[str] | None
    arrived_at: datetime | None


def current_leg(trip: Any) -> Any:
    """The leg of a trip started and not yet done, or None."""
    return next((leg for leg in trip.legs if leg.status not in DONE_OR_PENDING), None)


def is_under_way(leg: LegLike | None) -> bool:
    """Whether a leg is being driven (or docked at its end, not yet arrived)."""
    return leg is not None and leg.status in UNDER_WAY


def dwell_over(leg: LegLike | None, now: datetime, load_s: float | None, receipt_s: float | None):
    """Whether a leg waits at its dock and its configured dwell has run out (simulation)."""
    if leg is None or leg.status != "arrived" or leg.arrived_at is None:
        return False
    dwell = load_s if leg.kind == "pickup" else receipt_s
    return dwell is not None and now >= leg.arrived_at + timedelta(seconds=dwell)
