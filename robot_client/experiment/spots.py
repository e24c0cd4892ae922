"""The experiment's spots, found from a tunnel map's geometry.

Every spot is an approach: the robot drives along the straight stretch of the tunnel that
leaves `node` on side `entry`, toward `node`, on the right-hand wall's setpoint line. Axial
distances are measured from the node's centre out along that side (`along_m`); `right` is the
robot's right-hand side. A hallway is the longest stretch clear of obstacles; an intersection
spot is an approach to an intersection with the exit each manoeuvre takes (the dispatcher's
own turn rule, `server.domain.navigation.turn`, names it); a docking spot is the approach to a
destination's dock; a collision spot is a hallway with an obstacle placed across the robot's
line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from robot_client.experiment.behaviours import BEHAVIOURS, MANOEUVRES
from server.domain.navigation import turn
from sim.geometry import node_half_sizes_m
from sim.map_model import SIDE_VECTORS, SIDES, Obstacle, TunnelMap

APPROACH_M = 4.0  # [m] of tunnel driven before the node's square (intersections, docks)
MIN_APPROACH_M = 2.0  # [m] the least such run-up a spot may have
BRANCH_DEPTH_M = 2.0  # [m] beyond the square: the robot is then in a branch
HALLWAY_MAX_M = 30.0  # [m] the longest wall-following run
HALLWAY_MIN_M = 4.0
END_MARGIN_M = 1.5  # [m] a hallway run stops this far before the next node's square
OBSTACLE_AHEAD_M = 2.5  # [m] from the collision run's start to the obstacle
OBSTACLE_RADIUS_M = 0.25  # the paper's obstacle
OBSTACLE_LEFT_M = 0.1  # [m] left of the robot's line: met head-on, seen late by the wall sector
PASSED_M = 1.5  # [m] beyond the obstacle's centre: it has been passed
CLEARANCE_M = 2.0  # [m] kept between a spot's run and any obstacle of the map
BEYOND = "(beyond the trial)"  # a leg's end on a map too small to have one out of the way


@dataclass(frozen=True)
class Spot:
    """One place a trial starts from, and what it tests there."""

    behaviour: str
    map: TunnelMap  # the map the trial runs on (with the placed obstacle, for collisions)
    node: str  # the node approached
    entry: str  # the side of `node` the robot comes in by
    behind: str  # the node (or bend) the stretch starts from, for labels
    previous: str | None  # the node behind the robot (None: a bend)
    start_m: float  # the start's axial distance from the node's centre
    lateral_m: float  # the start's offset to the right of the tunnel's centre line
    half_m: float  # half the node's square
    width_m: float  # the approach tunnel's width
    end_m: float = 0.0  # hallway and collision runs end at this axial distance
    exit: str | None = None  # intersections: the side the instruction leaves by
    instruction: str | None = None  # what the dispatcher says at `node`
    obstacle_m: float | None = None  # collisions: the placed obstacle's axial distance
    onward: str | None = None  # intersections: the node the exit leads to
    leg_to: str = ""  # the leg's destination (the dock, for docking; else a far node)

    def answers(self) -> dict[str, tuple[str, str | None]]:
        """What the dispatcher answers at each beacon of the run: (instruction, next node).
        The beacon behind was passed (its manoeuvre done): `none`, next this spot's node."""
        found = {} if self.previous is None else {self.previous: ("none", self.node)}
        if self.instruction:
            found[self.node] = (self.instruction, self.onward)
        return found

    @property
    def label(self) -> str:
        """A short description for tables, as `I1 from south: l_turn` (a hallway's says how
        far out it starts, as `Loeb from north, 118 m out`)."""
        if self.instruction:
            return f"{self.node} from {self.entry}: {self.instruction}"
        return f"{self.node} from {self.entry}, {self.start_m:.0f} m out"

    def frame(self) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """The node's centre, the entry side's outward unit vector, the robot's right."""
        v = SIDE_VECTORS[self.entry]
        return self.map.node(self.node).position, v, (-v[1], v[0])

    def point(self, along_m: float, lateral_m: float) -> tuple[float, float]:
        """Map coordinates of an axial distance and a rightward offset."""
        (x, y), v, r = self.frame()
        return (x + v[0] * along_m + r[0] * lateral_m, y + v[1] * along_m + r[1] * lateral_m)

    def start_pose(self) -> tuple[float, float, float]:
        """The start (x, y, heading), driving toward the node."""
        x, y = self.point(self.start_m, self.lateral_m)
        _, v, _ = self.frame()
        return x, y, math.atan2(-v[1], -v[0])

    def obstacle_xy(self) -> tuple[float, float]:
        """Where the placed obstacle's centre is (collision spots)."""
        return self.point(self.obstacle_m, self.lateral_m - OBSTACLE_LEFT_M)

    def local(self, x: float, y: float) -> tuple[float, float]:
        """(axial, rightward) coordinates of a map point."""
        (cx, cy), v, r = self.frame()
        dx, dy = x - cx, y - cy
        return dx * v[0] + dy * v[1], dx * r[0] + dy * r[1]


@dataclass(frozen=True)
class Stretch:
    """A straight, obstacle-free piece of the tunnel on side `side` of `node`: axial [lo, hi]."""

    node: str
    side: str
    behind: str
    previous: str | None
    lo: float
    hi: float
    width_m: float


def find_spots(m: TunnelMap, setpoint_m: float) -> dict[str, list[Spot]]:
    """Every behaviour's spots on this map (an empty list where the map has none)."""
    half = node_half_sizes_m(m)
    stretches = [s for node in m.nodes for side in SIDES for s in _stretches(m, half, node.name,
                                                                            side)]
    lateral = {s: s.width_m / 2.0 - setpoint_m for s in stretches}
    spots = {name: [] for name in BEHAVIOURS}
    spots["wall_following"] = _hallways(m, half, stretches, lateral)
    spots["collision"] = [_with_obstacle(s, m) for s in spots["wall_following"]
                          if s.start_m - OBSTACLE_AHEAD_M - PASSED_M >= s.end_m]
    for s in stretches:
        if s.lo <= half[s.node] + 1e-9:
            for spot in _intersection_spots(m, half, s, lateral[s], stretches):
                spots[spot.behaviour].append(spot)
            spots["docking"] += _docking_spots(m, half, s, lateral[s])
    return spots


def _docking_spots(m: TunnelMap, half, s: Stretch, lateral_m: float) -> list[Spot]:
    """The approach `s` to a destination's dock, if its dead end has room to drive up."""
    start = min(half[s.node] + APPROACH_M, s.hi - 0.3)
    if m.node(s.node).kind != "destination" or start < half[s.node] + 1.0:
        return []
    return [Spot("docking", m, s.node, s.side, s.behind, s.previous, start, lateral_m,
                 half[s.node], s.width_m, instruction="dock", leg_to=s.node)]


def _hallways(m: TunnelMap, half, stretches: list[Stretch], lateral) -> list[Spot]:
    """The longest runs (at least 80% of the best), longest first."""
    runs = []
    for s in stretches:
        start = s.hi - 0.5
        end = max(s.lo + (END_MARGIN_M if s.lo <= half[s.node] + 1e-9 else 0.5),
                  start - HALLWAY_MAX_M)
        if start - end >= HALLWAY_MIN_M:
            runs.append(Spot("wall_following", m, s.node, s.side, s.behind, None, start, lateral[s],
                             half[s.node], s.width_m, end_m=end,
                             leg_to=_far_node(m, s.node, {s.node, s.behind})))
    if not runs:
        return []
    best = max(r.start_m - r.end_m for r in runs)
    runs = [r for r in runs if r.start_m - r.end_m >= 0.8 * best - 1e-9]
    return sorted(runs, key=lambda r: (-(r.start_m - r.end_m), r.node, r.entry))


def _with_obstacle(hallway: Spot, m: TunnelMap) -> Spot:
    """The hallway with a cylinder placed across the robot's line, a little ahead of its start."""
    along = hallway.start_m - OBSTACLE_AHEAD_M
    x, y = replace(hallway, obstacle_m=along).obstacle_xy()
    node = m.node(hallway.node)
    placed = Obstacle(hallway.node, x - node.x, y - node.y, "cylinder", OBSTACLE_RADIUS_M)
    return replace(hallway, behaviour="collision", map=replace(m, obstacles=m.obstacles
                                                                + (placed,)),
                   obstacle_m=along, end_m=along - PASSED_M)


def _intersection_spots(m, half, s: Stretch, lateral_m: float, stretches) -> list[Spot]:
    """The approach `s` to an intersection, once per exit whose branch has room to be seen."""
    if m.node(s.node).kind != "intersection" or len(m.tunnels_at(s.node)) < 3:
        return []
    start = min(half[s.node] + APPROACH_M, s.hi - 0.5)
    if start < half[s.node] + MIN_APPROACH_M:
        return []
    found = []
    for exit_side in SIDES:
        branch = next((b for b in stretches if b.node == s.node and b.side == exit_side
                       and b.lo <= half[s.node] + 1e-9), None)
        if branch is None or branch.hi < half[s.node] + BRANCH_DEPTH_M + 0.5:
            continue
        manoeuvre = turn(s.side, exit_side)
        behaviour = next(k for k, v in MANOEUVRES.items() if v == manoeuvre)
        tunnel = m.tunnel_on(s.node, exit_side)
        onward = tunnel.other(s.node)
        found.append(Spot(behaviour, m, s.node, s.side, s.behind, s.previous, start, lateral_m,
                          half[s.node], s.width_m, exit=exit_side, instruction=manoeuvre,
                          onward=onward,
                          leg_to=_far_node(m, s.node, {s.node, s.behind, onward})))
    return found


def _stretches(m: TunnelMap, half, node: str, side: str) -> list[Stretch]:
    """The obstacle-free stretches of the first straight piece of the tunnel on `side`."""
    tunnel = m.tunnel_on(node, side)
    if tunnel is None:
        return []
    path = m.path_of(tunnel)
    if tunnel.b == node:
        path = path[::-1]
    (x0, y0), (x1, y1) = path[0], path[1]
    width = m.width_of(tunnel)
    bend = len(path) > 2
    far = math.hypot(x1 - x0, y1 - y0) - (width / 2.0 + 0.5 if bend else half[tunnel.other(node)])
    behind = f"a bend of {tunnel.label}" if bend else tunnel.other(node)
    cuts = sorted(_obstacle_cuts(m, node, side, width))
    pieces, lo = [], half[node]
    for a, b in cuts:
        if a > lo:
            pieces.append((lo, min(a, far)))
        lo = max(lo, b)
    pieces.append((lo, far))
    previous = None if bend else tunnel.other(node)
    return [Stretch(node, side, behind, previous, a, b, width) for a, b in pieces if b - a > 1.0]


def _obstacle_cuts(m: TunnelMap, node: str, side: str, width: float) -> list[tuple[float, float]]:
    """The axial intervals near the map's obstacles in this tunnel, to keep clear of."""
    n, v = m.node(node), SIDE_VECTORS[side]
    cuts = []
    for o in m.obstacles:
        near = m.node(o.near)
        dx, dy = near.x + o.dx_m - n.x, near.y + o.dy_m - n.y
        along, across = dx * v[0] + dy * v[1], -dx * v[1] + dy * v[0]
        size = o.radius_m if o.radius_m is not None else math.hypot(*o.size_m) / 2.0
        if abs(across) <= width / 2.0 + size:
            cuts.append((along - size - CLEARANCE_M, along + size + CLEARANCE_M))
    return cuts


def _far_node(m: TunnelMap, node: str, exclude: set[str]) -> str:
    """The node farthest from `node` outside `exclude`: a leg's end the trial never nears (on
    a map with no such node, a name no node has)."""
    here = m.node(node)
    others = [n for n in m.nodes if n.name not in exclude]
    if not others:
        return BEYOND
    return max(others, key=lambda n: (math.dist(n.position, here.position), n.name)).name
