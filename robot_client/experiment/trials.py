"""One seeded, noisy trial: the real Hermes agent, robot client and perception on a simulated
robot at a spot, in lock-step with the simulator (one control period, then the world's ticks
up to the next), judged on the ground truth by the behaviour's criterion."""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

import numpy as np

from agent.ast import Program
from robot_client.agent_factory import build_agent
from robot_client.config import RobotConfig
from robot_client.experiment.criteria import JUDGES
from robot_client.experiment.dispatcher import TrialDispatcher
from robot_client.experiment.spots import Spot
from robot_client.robot import RobotClient
from sim.simulator import SimConfig, Simulator
from sim.world import World, build_world

SIM = SimConfig()  # 50 Hz steps: coarser ones miss bumps
JITTER_ALONG_M = 0.3  # the start's spread along the tunnel
JITTER_LATERAL_M = 0.03  # ... across it
JITTER_HEADING_DEG = 3.0  # ... and of its heading
TIMEOUT_S = {"docking": 90.0, "collision": 90.0}  # intersections: 90 s; hallways: by length
INTERSECTION_TIMEOUT_S = 90.0


@dataclass
class TrialResult:
    """What one trial did and how it was judged."""

    behaviour: str
    index: int
    spot: Spot
    ok: bool
    why: str
    seconds: float  # simulated
    pose: tuple[float, float, float]  # the final true pose
    collisions: int
    wall: list[tuple[float, float]] = field(default_factory=list)  # (t, true wall distance)
    stages_ns: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int64))


class WorldCache:
    """Builds each spot map's world once per run."""

    def __init__(self) -> None:
        self.worlds: dict[int, tuple[object, World]] = {}

    def world(self, spot: Spot) -> World:
        """The world of the spot's map."""
        key = id(spot.map)
        if key not in self.worlds:
            self.worlds[key] = (spot.map, build_world(spot.map))
        return self.worlds[key][1]


def timeout_s(spot: Spot, cruise_mps: float) -> float:
    """How long a trial at `spot` may take."""
    if spot.behaviour == "wall_following":
        return (spot.start_m - spot.end_m) / cruise_mps * 1.5 + 10.0
    return TIMEOUT_S.get(spot.behaviour, INTERSECTION_TIMEOUT_S)


def run_trial(spot: Spot, index: int, seed: int, config: RobotConfig, worlds: WorldCache,
              program: Program | None = None) -> TrialResult:
    """Runs trial `index` at `spot` (the same seed and index give the same trial)."""
    rng = random.Random(f"{seed}:{spot.behaviour}:{index}")
    sim = Simulator(worlds.world(spot), [_jittered(spot, rng)], seed=rng.getrandbits(32),
                    config=SIM)
    clock = lambda: sim.now_s  # noqa: E731
    link = TrialDispatcher(spot.leg_to, spot.answers())
    agent = build_agent("experiment", config, random.Random(rng.getrandbits(32)), clock,
                        program=program, record=True)
    robot = RobotClient("experiment", agent, sim.robot(0), link, config, clock)
    setpoint = config.beliefs["wallFollowDistanceSetpoint"]
    judge = JUDGES[spot.behaviour](spot, sim, setpoint)
    ticks = max(1, round(config.perception.period_s * 1e6 / sim.config.tick_us))
    limit = timeout_s(spot, sim.config.body.max_speed_mps)
    while not judge.done and sim.now_s < limit:
        robot.period()
        for _ in range(ticks):
            sim.step()
        judge.observe()
    ok, why = judge.verdict()
    records = agent.recorder.records
    stages = np.array([r[1:4] for r in records], dtype=np.int64).reshape(-1, 3)
    x, y, theta = (float(v) for v in sim.poses[0])
    return TrialResult(spot.behaviour, index, spot, ok, why, sim.now_s, (x, y, theta),
                       int(sim.collisions[0]), getattr(judge, "trace", []), stages)


def _jittered(spot: Spot, rng: random.Random) -> tuple[float, float, float]:
    """The spot's start, spread a little by the trial's generator."""
    along = spot.start_m + rng.uniform(-JITTER_ALONG_M, JITTER_ALONG_M)
    if spot.behaviour in ("wall_following", "collision"):
        along = min(along, spot.start_m)  # a hallway run starts where its stretch allows
    x, y = spot.point(along, spot.lateral_m + rng.uniform(-JITTER_LATERAL_M, JITTER_LATERAL_M))
    _, _, heading = spot.start_pose()
    return x, y, heading + math.radians(rng.uniform(-JITTER_HEADING_DEG, JITTER_HEADING_DEG))
