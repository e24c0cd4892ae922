"""A dock holds one robot: who holds each dock, who may head for one, and how a wait that would
never end is broken (pure functions of plain data).

A dock is held by every online robot at it (its last beacon is the dock: docked, or in the dead
end on its way in or out) and by every online robot whose current leg ends there (driving,
docking, or docked waiting for loading or receipt). A leg starts only towards a dock no other
robot holds; until then its robot waits where it is, docked. Two waits would never end, and are
broken by sending a robot to a free dock (a repositioning leg):
- an idle robot (no trip) at a dock that a waiting robot needs: nothing else would move it;
- robots waiting in a ring (A at X waits for Y, held by B waiting for X): the one asking moves.
With every dock held, there is no free dock to move to, and the ring waits.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

Distance = Callable[[str | None, str], float | None]
DOCK_KIND = "destination"  # the map's node kind of a building's dock (a dead end)


@dataclass(frozen=True)
class Place:
    """An online robot as the dock rule sees it."""

    robot: int
    at: str | None  # its last beacon
    heading: str | None = None  # where its current leg ends (None: no leg under way)
    waiting_for: str | None = None  # the dock of its next leg, while no leg is under way
    idle: bool = False  # no trip at all


Holds = dict[str, set[int]]  # dock -> the robots holding it


def docks_of(nodes: dict[str, str]) -> set[str]:
    """The docks among the map's nodes (name -> kind)."""
    return {name for name, kind in nodes.items() if kind == DOCK_KIND}


def holders(places: Iterable[Place], docks: set[str]) -> Holds:
    """Each held dock and its holders: the robots at it and those whose current leg ends there."""
    holds: Holds = {}
    for place in places:
        for dock in {place.at, place.heading}:
            if dock in docks:
                holds.setdefault(dock, set()).add(place.robot)
    return holds


def free_for(dock: str, robot: int, holds: Holds) -> bool:
    """Whether `robot` may head for `dock`: no other robot holds it."""
    return holds.get(dock, set()) <= {robot}


class PickupRule:
    """The dock rule in a matching: a delivery goes only to a robot that may head for its pickup
    dock (any robot when no one holds it, the idle robot sitting there when it does, no one
    when a busy robot holds it); each pairing holds the dock for the rest of the matching."""

    def __init__(self, holds: Holds, idle: Iterable[int]) -> None:
        self.holds = {dock: set(ids) for dock, ids in holds.items()}
        self.idle = set(idle)

    def allowed(self, pickup: str) -> set[int] | None:
        """The only robots that may take a delivery from `pickup` (None: any robot)."""
        held = self.holds.get(pickup)
        if not held:
            return None
        return held if held <= self.idle else set()

    def take(self, pickup: str, robot: int) -> None:
        """The robot is paired with a delivery from `pickup`: it holds that dock now."""
        self.holds.setdefault(pickup, set()).add(robot)
        self.idle.discard(robot)


def in_ring(robot: int, places: Iterable[Place], holds: Holds) -> bool:
    """Whether the robot waits in a ring: the holder of the dock it waits for waits, directly
    or through others, for a dock the robot holds."""
    waits = {p.robot: p.waiting_for for p in places if p.waiting_for is not None}
    seen: set[int] = set()
    frontier = [robot]
    while frontier:
        current = frontier.pop()
        dock = waits.get(current)
        for holder in holds.get(dock, set()) if dock else ():
            if holder == robot:
                return True
            if holder not in seen:
                seen.add(holder)
                frontier.append(holder)
    return False


def must_make_way(robot: int, places: list[Place], holds: Holds) -> bool:
    """Whether the robot should leave its dock for a free one: it is idle at a dock another
    robot waits for, or it waits in a ring."""
    me = next((p for p in places if p.robot == robot), None)
    if me is None or me.at is None:
        return False
    if me.idle:
        return any(p.waiting_for == me.at and p.robot != robot for p in places)
    return me.waiting_for is not None and in_ring(robot, places, holds)


def refuge(
    start: str, holds: Holds, places: Iterable[Place], docks: set[str], distance: Distance
) -> str | None:
    """The nearest free dock from `start` (no holder, no robot waiting for it; reachable over
    open tunnels; ties by name), or None when there is none."""
    wanted = {p.waiting_for for p in places}
    reachable = [
        (d, dock)
        for dock in docks
        if dock != start and not holds.get(dock) and dock not in wanted
        if (d := distance(start, dock)) is not None
    ]
    return min(reachable)[1] if reachable else None
