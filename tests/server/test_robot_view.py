"""What staff read of a robot after its reports: the pose it sent, and its `undocked` event
(off the dock, and on its way when the leg is a pickup)."""

from __future__ import annotations

from sqlalchemy import select

from server.models import Event


async def robot_views(hermes, robot) -> list[dict]:
    """The robot as `GET /api/v1/robots/{id}` and as its entry in `GET /api/v1/robots` show it."""
    one = await hermes.client.get(f"/api/v1/robots/{robot.id}", headers=hermes.staff)
    listed = await hermes.client.get("/api/v1/robots", headers=hermes.staff)
    assert one.status_code == 200 and listed.status_code == 200
    return [one.json(), next(r for r in listed.json() if r["id"] == robot.id)]


async def test_the_pose_a_robot_reports_is_the_pose_staff_read(hermes):
    robot, other = hermes.add_robot("r1"), hermes.add_robot("r2")
    pose = {"x": 4.25, "y": -1.5, "yaw": 0.75}
    await hermes.heartbeat(robot, last_beacon="I1", pose=pose)
    await hermes.heartbeat(other, last_beacon="B3", pose={"x": -9.0, "y": 0.5, "yaw": 3.0})
    for view in await robot_views(hermes, robot):
        assert view["pose"] == pose and view["last_beacon"] == "I1"
    moved = {"x": 0.125, "y": 6.5, "yaw": -1.25}
    await hermes.heartbeat(robot, last_beacon="I1", pose=moved)
    assert [v["pose"] for v in await robot_views(hermes, robot)] == [moved, moved]


async def test_a_report_without_a_pose_leaves_none_to_read(hermes):
    robot = hermes.add_robot("r1")
    await hermes.heartbeat(robot, last_beacon="I1", pose={"x": 1.0, "y": 2.0, "yaw": 0.0})
    await hermes.heartbeat(robot, last_beacon="I1")  # a robot that only knows its beacon
    assert [v["pose"] for v in await robot_views(hermes, robot)] == [None, None]


def _logged(hermes, kind: str) -> list[dict]:
    with hermes.db() as session:
        return [e.data for e in session.scalars(select(Event).where(Event.kind == kind))]


async def test_undocked_on_a_pickup_leg_puts_the_mail_on_its_way(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    delivery = await hermes.submit(pickup="Building 2")
    await hermes.request_trip(robot)
    assert (await hermes.delivery(delivery["id"]))["status"] == "assigned"
    event = {"type": "undocked", "node": "B1", "detail": "leaving home"}
    assert await hermes.robot_call(robot, "events", event) == {"ok": True}
    assert (await hermes.delivery(delivery["id"]))["status"] == "picking_up"
    assert [v["docked"] for v in await robot_views(hermes, robot)] == [False, False]
    assert _logged(hermes, "robot_undocked") == [event]


async def test_undocked_without_a_trip_only_leaves_the_dock(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    await hermes.robot_call(robot, "events", {"type": "undocked"})
    views = await robot_views(hermes, robot)
    assert [(v["docked"], v["state"], v["trip_id"]) for v in views] == [(False, "idle", None)] * 2
    await hermes.robot_call(robot, "events", {"type": "docked", "node": "B1"})
    assert [v["docked"] for v in await robot_views(hermes, robot)] == [True, True]


async def test_undocked_on_a_delivery_leg_changes_no_status(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    delivery = await hermes.submit(pickup="Building 1", destination="Building 3")
    await hermes.request_trip(robot)  # already docked at the pickup: waiting to be loaded
    await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/loaded")
    assert (await hermes.request_trip(robot))["leg"] == {"kind": "delivery", "to": "B3"}
    await hermes.robot_call(robot, "events", {"type": "undocked", "node": "B1"})
    assert (await hermes.delivery(delivery["id"]))["status"] == "delivering"
    assert [v["docked"] for v in await robot_views(hermes, robot)] == [False, False]
