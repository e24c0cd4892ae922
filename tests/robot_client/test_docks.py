"""End to end on the test maze: two robots whose deliveries end at one dock. The simulator's state
is checked at every control period: no dock ever has two robots in it or heading for it."""

from __future__ import annotations

import math
from collections import Counter

DOCKS = ["B1", "B2", "B3", "B4", "B5"]  # the test maze's docks (sim/maps/test-maze.json)


def docked_at(hermes, index: int) -> str | None:
    """The dock robot `index` is docked at in the simulator, if any."""
    if not bool(hermes.sim.docked[index]):
        return None
    x, y, _ = hermes.sim.poses[index]
    for dock in DOCKS:
        pose = hermes.sim.world.dock_at(dock).pose
        if math.hypot(x - pose[0], y - pose[1]) < 0.3:
            return dock
    return None


def claims(hermes, fleet) -> Counter:
    """How many robots each dock has: docked in it, or on a leg the server gave towards it."""
    count: Counter = Counter()
    for index, robot in enumerate(fleet.robots):
        count.update({docked_at(hermes, index), robot.leg_to} - {None})
    return count


async def test_two_robots_bound_for_one_dock_never_share_it(hermes_run):
    hermes = await hermes_run("test-maze")
    fleet = await hermes.add_fleet(["B1", "B3"])
    first = await hermes.submit("Building 1", "Building 2")  # each picks up at its own dock
    second = await hermes.submit("Building 3", "Building 2")
    waited_docked, legs_to = [], [set(), set()]
    deadline, next_check = hermes.sim.now_s + 900, hermes.sim.now_s
    while True:
        await fleet.period(lockstep=True)
        shared = {dock: n for dock, n in claims(hermes, fleet).items() if n > 1}
        assert not shared, f"at {hermes.sim.now_s:.1f} s: {shared}"
        for index, robot in enumerate(fleet.robots):
            if robot.waiting_for is not None:
                waited_docked.append((index, robot.waiting_for, docked_at(hermes, index)))
            legs_to[index].add(robot.leg_to)
        if hermes.sim.now_s >= next_check:
            next_check += 5.0
            if await hermes.all_delivered():
                break
        assert hermes.sim.now_s < deadline, "the deliveries were not done in time"

    done = {d["id"]: d for d in await hermes.deliveries()}
    assert {done[first]["status"], done[second]["status"]} == {"delivered"}
    # one robot was told to wait for B2 and waited docked at its pickup, clear of the tunnels
    assert waited_docked and {(dock, at) for _i, dock, at in waited_docked} <= {
        ("B2", "B1"),
        ("B2", "B3"),
    }
    waiter = waited_docked[0][0]
    other = 1 - waiter
    assert "B1" in legs_to[other] or "B3" in legs_to[other]  # the first made way to a free dock
