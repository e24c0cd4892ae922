"""End to end on the test maze: real server in-process, simulator, Hermes agents."""

from __future__ import annotations

import math

from sqlalchemy import select

from server.models import Event

STATUSES = ["queued", "assigned", "picking_up", "awaiting_load", "delivering",
            "awaiting_receipt", "delivered"]


def layers_reported(hermes, robot_id: int) -> set[str]:
    """The layers the robot's heartbeats reported."""
    with hermes.app.state.session_factory() as session:
        rows = session.scalars(select(Event).where(Event.robot_id == robot_id,
                                                   Event.kind == "state"))
        return {e.data["layer"] for e in rows}


def instructions(hermes, robot_id: int) -> list[tuple[str, str]]:
    """(node, instruction) of every beacon answer the server gave the robot, in order."""
    with hermes.app.state.session_factory() as session:
        rows = session.scalars(select(Event).where(Event.robot_id == robot_id,
                                                   Event.kind == "instruction")
                               .order_by(Event.id))
        return [(e.data["node"], e.data["instruction"]) for e in rows]


async def test_one_robot_delivers_one_parcel_from_pickup_to_destination(hermes_run):
    hermes = await hermes_run("test-maze")
    fleet = await hermes.add_fleet(["B1"])
    delivery = await hermes.submit("Building 2", "Building 4")

    assert await fleet.run(900, until=hermes.all_delivered)

    [done] = await hermes.deliveries()
    assert done["id"] == delivery and [s["status"] for s in done["steps"]] == STATUSES
    x, y, _ = hermes.sim.poses[0]
    dock = hermes.sim.world.dock_at("B4").pose
    assert math.hypot(x - dock[0], y - dock[1]) < 0.1 and bool(hermes.sim.docked[0])
    said = instructions(hermes, fleet.robots[0].link.robot_id)
    # both leave a dock turning round (undocking backs straight out, facing the dock)
    assert said[:2] == [("B1", "u_turn"), ("I1", "l_turn")]  # a fresh robot leaves its dock
    assert ("B2", "dock") in said and ("B2", "u_turn") in said  # and one that arrived
    assert said[-1] == ("B4", "dock")
    assert {"wall_following", "intersection_handling", "docking", "undocking"} <= layers_reported(
        hermes, fleet.robots[0].link.robot_id)
    assert int(hermes.sim.collisions[0]) == 0


def minds_reported(hermes, robot_id: int) -> list[dict]:
    """The `mind` of every heartbeat the robot sent, in order."""
    with hermes.app.state.session_factory() as session:
        rows = session.scalars(select(Event).where(Event.robot_id == robot_id,
                                                   Event.kind == "state").order_by(Event.id))
        return [e.data["mind"] for e in rows if e.data.get("mind")]


async def test_the_heartbeat_carries_the_agents_mind(hermes_run):
    hermes = await hermes_run("test-maze")
    fleet = await hermes.add_fleet(["B1"])
    await hermes.submit("Building 2", "Building 4")

    assert await fleet.run(900, until=hermes.all_delivered)

    minds = minds_reported(hermes, fleet.robots[0].link.robot_id)
    turning = [m for m in minds if m["layer"] == "intersection_handling"]
    assert turning and all(any("!handleIntersection(" in i for i in m["intentions"])
                           for m in turning)
    assert any("hasTrip" in m["beliefs"] for m in turning)
    assert any(b.startswith("navigation(") for m in turning for b in m["beliefs"])
    assert any(b.startswith("facingWall(") for m in minds for b in m["beliefs"])
    standing = {"speed", "wallFollowDistanceSetpoint", "uTurnAimAngle"}
    assert not any(b.split("(")[0] in standing for m in minds for b in m["beliefs"])
