"""What a robot's reports mean for its trip: pure rules over its beacons and its current leg."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from server.domain.navigation import NoRoute, decide
from server.domain.routing import Topology
from server.domain.trip import LegLike, is_under_way

TripStep = Literal["mark_moving", "arrive"] | None  # what a report does to the robot's trip


def moved(last: str | None, previous: str | None, beacon: str) -> tuple[str, str | None]:
    """(last, previous) beacons once the closest one is `beacon`: the one before is kept for
    the robot's heading, and a beacon reported again changes nothing."""
    return (beacon, last) if last != beacon else (beacon, previous)


def after_state(leg: LegLike | None, *, docked: bool, last_beacon: str | None) -> TripStep:
    """A state report's step: off the dock on a pickup leg, or docked where the leg docks."""
    if leg is None:
        return None
    if leg.kind == "pickup" and leg.status == "active" and not docked:
        return "mark_moving"
    if leg.status == "docking" and docked and last_beacon == leg.to_node:
        return "arrive"
    return None


def after_event(leg: LegLike | None, kind: str, node: str | None) -> TripStep:
    """A body event's step: undocked on a pickup leg, or docked at the leg's destination."""
    if leg is None:
        return None
    if kind == "undocked" and leg.kind == "pickup":
        return "mark_moving"
    if kind == "docked" and is_under_way(leg) and node == leg.to_node:
        return "arrive"
    return None


@dataclass(frozen=True)
class BeaconStep:
    """The instruction at a beacon and what it changes: the leg's route, its docking, or the
    reason the leg can no longer be driven."""

    instruction: str
    next: str | None
    route: list[str] | None = None
    docking: bool = False
    failure: str | None = None


def at_beacon(
    topology: Topology, leg: LegLike | None, *, beacon: str, previous: str | None
) -> BeaconStep:
    """The instruction for the leg under way (`none` without one, or with no route left)."""
    if not is_under_way(leg):
        return BeaconStep("none", None)
    try:
        decision = decide(
            topology, beacon=beacon, previous=previous, goal=leg.to_node, route=leg.route
        )
    except NoRoute as exc:
        return BeaconStep("none", None, failure=str(exc))
    docking = decision.instruction == "dock"
    return BeaconStep(decision.instruction, decision.next, decision.route, docking)
