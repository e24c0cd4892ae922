"""A fleet of simulated robots, each with its own agent and client, in one world, against a
dispatch server: placing them at their home docks, and running them period by period.

The loop runs on asyncio: robot calls are tasks that go on while the simulation steps. In
lock-step mode (tests, experiments) each period's calls are awaited before time moves on, so
a run is the same for the same seed whatever the machine's speed; paced mode runs at `speed`
times the wall clock against a real server and waits for nobody.
"""

from __future__ import annotations

import asyncio
import random
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass

import httpx

from robot_client.agent_factory import build_agent
from robot_client.config import RobotConfig
from robot_client.link import ServerLink
from robot_client.robot import RobotClient
from sim.simulator import Simulator


@dataclass(frozen=True)
class Registered:
    """A robot known to the server: its id, name, token and home dock."""

    id: int
    name: str
    token: str
    home: str


def place_at_docks(sim: Simulator, homes: list[str]) -> None:
    """Puts robot i docked at the dock of `homes[i]` (adding robots as needed)."""
    for index, home in enumerate(homes):
        pose = sim.world.dock_at(home).pose
        if index >= sim.robot_count:
            sim.add_robot(pose)
        sim.poses[index] = pose
        sim.docked[index] = True


def build_robots(sim: Simulator, client: httpx.AsyncClient, registered: list[Registered],
                 config: RobotConfig, seed: int) -> list[RobotClient]:
    """One client per registered robot, driving simulated robot i, with seeded generators."""
    robots = []
    for index, robot in enumerate(registered):
        rng = random.Random(f"{seed}:{robot.name}")
        link = ServerLink(client, robot.id, robot.token, config.link, rng, lambda: sim.now_s)
        agent = build_agent(robot.name, config, rng, lambda: sim.now_s)
        robots.append(RobotClient(robot.name, agent, sim.robot(index), link, config,
                                  lambda: sim.now_s))
    return robots


class Fleet:
    """The simulator and its robot clients, advanced one perception period at a time."""

    def __init__(self, sim: Simulator, robots: list[RobotClient], period_s: float = 0.1) -> None:
        self.sim, self.robots = sim, robots
        self.ticks_per_period = max(1, round(period_s * 1e6 / sim.config.tick_us))

    async def period(self, lockstep: bool) -> None:
        """Every robot's control period, then the world's ticks up to the next one."""
        for robot in self.robots:
            robot.period()
        if lockstep:
            await asyncio.gather(*(robot.link.settle() for robot in self.robots))
        else:
            await asyncio.sleep(0)
        for _ in range(self.ticks_per_period):
            self.sim.step()

    async def run(self, seconds: float, *, lockstep: bool = True, speed: float | None = None,
                  until: Callable[[], Awaitable[bool]] | None = None, check_every_s: float = 5.0,
                  on_check: Callable[[Fleet], Awaitable[None]] | None = None,
                  clock: Callable[[], float] = time.monotonic) -> bool:
        """Runs for `seconds` of simulated time, or until `until()` holds (checked every
        `check_every_s`); paced at `speed` times the wall clock if given. True if `until` held."""
        end_s, next_check = self.sim.now_s + seconds, self.sim.now_s
        started_wall, started_sim = clock(), self.sim.now_s
        while self.sim.now_s < end_s - 1e-9:
            await self.period(lockstep)
            if speed is not None:
                ahead = (self.sim.now_s - started_sim) / speed - (clock() - started_wall)
                if ahead > 0:
                    await asyncio.sleep(ahead)
            if self.sim.now_s >= next_check:
                next_check += check_every_s
                if on_check is not None:
                    await on_check(self)
                if until is not None and await until():
                    return True
        return False

    async def announce(self) -> None:
        """Every robot reports its state once, before any asks for a trip: the server then
        knows the whole fleet (and who is nearest to each parcel) from the first request."""
        for robot in self.robots:
            robot.announce()
        await asyncio.gather(*(robot.link.settle() for robot in self.robots))

    async def close(self) -> None:
        """Waits for the calls still under way."""
        await asyncio.gather(*(robot.link.settle() for robot in self.robots))
