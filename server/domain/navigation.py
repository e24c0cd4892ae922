"""Navigation decisions: the turn table and the instruction at each beacon (pure functions)."""

from __future__ import annotations

from dataclasses import dataclass

from server.domain.routing import Topology

SIDES = ("north", "east", "south", "west")  # clockwise
# Quarter turns clockwise from the entry side to the exit side -> the manoeuvre.
_TURNS = {0: "u_turn", 1: "l_turn", 2: "forward", 3: "r_turn"}


class NoRoute(Exception):
    """No open route leads from where the robot is to where its leg goes."""


def turn(entry_side: str, exit_side: str) -> str:
    """The manoeuvre that enters a node from `entry_side` and leaves it by `exit_side`."""
    steps = (SIDES.index(exit_side) - SIDES.index(entry_side)) % 4
    return _TURNS[steps]


@dataclass(frozen=True)
class Decision:
    """The instruction at one beacon, the node after it, and the route it follows."""

    instruction: str
    next: str | None
    route: list[str]


def decide(
    topology: Topology, *, beacon: str, previous: str | None, goal: str, route: list[str] | None
) -> Decision:
    """Decides what a robot at `beacon`, coming from `previous`, does to reach `goal`."""
    if beacon == goal:
        return Decision("dock", None, route or [goal])
    if not route or beacon not in route[:-1] or not topology.is_open(_rest(route, beacon)):
        route = topology.route(beacon, goal)
        if route is None:
            raise NoRoute(f"no open route from {beacon} to {goal}")
    index = route.index(beacon)
    following = route[index + 1]
    came_from = _came_from(topology, beacon, previous, route, index)
    return Decision(_instruction(topology, beacon, came_from, following), following, route)


def _rest(route: list[str], beacon: str) -> list[str]:
    """The part of a route still ahead of the robot at `beacon`."""
    return route[route.index(beacon) :]


def _came_from(
    topology: Topology, beacon: str, previous: str | None, route: list[str], index: int
) -> str | None:
    """Where the robot entered `beacon` from: its previous beacon, else the route's node before."""
    if previous is not None and topology.side_towards(beacon, previous) is not None:
        return previous
    return route[index - 1] if index > 0 else None


def _instruction(topology: Topology, beacon: str, came_from: str | None, following: str) -> str:
    """The turn-table manoeuvre, or `none` where there is no choice to make.

    Leaving a dock: a robot docked at a dead end faces its end wall, and undocking backs it
    straight out, so the leg's first instruction there is `u_turn`, whether the robot has just
    arrived (it came from `following`) or starts fresh (its way in unknown)."""
    if came_from is None and topology.degree.get(beacon, 0) == 1:
        came_from = following  # at the dock a leg starts from, facing it: it turns round
    if came_from is None:
        return "none"  # a start away from a dock, its way in unknown: nothing to decide
    if topology.degree.get(beacon, 0) <= 2 and came_from != following:
        return "none"  # a bend or a straight: following the wall is the way
    entry = topology.side_towards(beacon, came_from)
    exit_ = topology.side_towards(beacon, following)
    return turn(entry, exit_)
