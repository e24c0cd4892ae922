"""End to end when things go wrong: a robot that stops mid-trip, a server that restarts."""

from __future__ import annotations

from sqlalchemy import select

from server.models import Event


def beacons_stored(hermes, robot_id: int) -> list[str]:
    """The beacons the server stored for a robot, in order (a leg's start beacon is reported
    again when the leg starts: one entry here)."""
    with hermes.app.state.session_factory() as session:
        rows = session.scalars(select(Event).where(Event.robot_id == robot_id,
                                                   Event.kind == "beacon").order_by(Event.id))
        stored = [e.data["beacon"] for e in rows]
    return [b for i, b in enumerate(stored) if i == 0 or stored[i - 1] != b]


async def test_a_robot_that_stops_mid_trip_has_its_mail_requeued_and_delivered_by_another(
        hermes_run):
    hermes = await hermes_run("test-maze", heartbeat_timeout_s=10.0)
    fleet = await hermes.add_fleet(["B1", "B3"])
    first, second = fleet.robots
    delivery = await hermes.submit("Building 2", "Building 4")

    async def picking_up() -> bool:
        [d] = await hermes.deliveries()
        return d["status"] == "picking_up" and hermes.sim.poses[0][0] < 6.0
    assert await fleet.run(120, until=picking_up, check_every_s=0.5)
    [taken] = await hermes.deliveries()
    assert taken["robot_id"] == first.link.robot_id
    fleet.robots.remove(first)  # it stops: no more heartbeats, its body stands in the tunnel

    assert await fleet.run(900, until=hermes.all_delivered)
    [done] = await hermes.deliveries()
    statuses = [s["status"] for s in done["steps"]]
    assert done["id"] == delivery and done["robot_id"] == second.link.robot_id
    assert statuses.count("queued") == 2 and statuses.count("assigned") == 2
    assert statuses[-1] == "delivered"


async def test_a_server_restarting_mid_run_loses_nothing(hermes_run):
    hermes = await hermes_run("test-maze", heartbeat_timeout_s=60.0)
    fleet = await hermes.add_fleet(["B1"])
    robot = fleet.robots[0]
    await hermes.submit("Building 2", "Building 4")

    async def near_i1() -> bool:
        return hermes.sim.poses[0][0] < 5.0  # heading west from B1, I1 is next
    assert await fleet.run(120, until=near_i1, check_every_s=0.5)
    await hermes.stop()
    await fleet.run(15)  # the robot drives on; what it reports waits for the server
    assert not robot.link.reachable and robot.link.pending > 0
    await hermes.start()  # the same database, a new server process

    assert await fleet.run(900, until=hermes.all_delivered)
    [done] = await hermes.deliveries()
    assert done["steps"][-1]["status"] == "delivered"
    assert "offline" not in {s.get("reason") or "" for s in done["steps"]}
    assert beacons_stored(hermes, robot.link.robot_id) == robot.beacons  # every one, in order
