"""Robots' reports: what a heartbeat stores, how it moves a trip on, and how reports arriving
together are written together, each answered on its own."""

from __future__ import annotations

import asyncio
import json

from sqlalchemy import func, select, text

from server.models import Event, Robot
from server.protocol import StateReport
from server.runtime.robot_writer import beacons_first
from server.services import robots
from server.services.robot_calls import Call


def _robot_row(hermes, robot_id):
    with hermes.db() as session:
        return session.get(Robot, robot_id)


def _count(hermes, kind: str) -> int:
    with hermes.db() as session:
        return session.scalar(select(func.count()).select_from(Event).where(Event.kind == kind))


async def test_heartbeats_update_the_row_and_the_log(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    hermes.clock.advance(1.0)
    pose = {"x": 4.0, "y": 0.2, "yaw": 3.14}
    await hermes.heartbeat(robot, layer="intersection", battery=0.5, last_beacon="I1", pose=pose)
    hermes.clock.advance(1.0)
    await hermes.heartbeat(robot, battery=0.4, last_beacon="I1")  # same beacon again, no pose
    row = _robot_row(hermes, robot.id)
    assert (row.layer, row.battery, row.docked) == ("wall_following", 0.4, False)
    assert (row.last_beacon, row.previous_beacon) == ("I1", "B1")
    assert row.pose_x is None and row.last_seen_at == hermes.clock()
    with hermes.db() as session:
        states = session.scalars(
            select(Event).where(Event.kind == "state").order_by(Event.id)
        ).all()
    assert [e.data["battery"] for e in states] == [0.9, 0.5, 0.4]
    assert states[1].data["pose"] == pose


async def test_heartbeats_move_a_trip_on_when_it_leaves_and_when_it_docks(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    delivery = await hermes.submit(pickup="Building 2")
    await hermes.request_trip(robot)
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")  # still at its dock
    assert (await hermes.delivery(delivery["id"]))["status"] == "assigned"
    await hermes.heartbeat(robot, docked=False, last_beacon="B1")
    assert (await hermes.delivery(delivery["id"]))["status"] == "picking_up"
    await hermes.beacon(robot, "I1")
    assert (await hermes.beacon(robot, "B2"))["instruction"] == "dock"
    await hermes.heartbeat(robot, docked=False, last_beacon="B2")  # not docked yet
    assert (await hermes.delivery(delivery["id"]))["status"] == "picking_up"
    await hermes.heartbeat(robot, docked=True, last_beacon="B2")
    assert (await hermes.delivery(delivery["id"]))["status"] == "awaiting_load"


async def test_a_refused_report_stores_nothing_not_even_a_sign_of_life(hermes):
    one, two = hermes.add_robot("r1"), hermes.add_robot("r2")
    await hermes.heartbeat(one)
    await hermes.heartbeat(two)
    seen = _robot_row(hermes, one.id).last_seen_at
    hermes.clock.advance(1.0)
    body = {"layer": "x", "battery": 0.1, "docked": False}
    wrong = await hermes.client.post(two.path("state"), json=body, headers=one.headers)
    assert wrong.status_code == 403
    unknown = await hermes.client.post(
        one.path("state"), json={**body, "last_beacon": "Q"}, headers=one.headers
    )
    assert unknown.status_code == 422 and unknown.json()["error"]["field"] == "last_beacon"
    assert _robot_row(hermes, two.id).battery == 0.9
    assert _robot_row(hermes, one.id).last_seen_at == seen
    assert _count(hermes, "state") == 2


async def test_an_idle_poll_with_nothing_queued_is_a_sign_of_life(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    hermes.clock.advance(5.0)
    assert await hermes.request_trip(robot) == {"instruction": "none", "retry_after_s": 2.0}
    assert _robot_row(hermes, robot.id).last_seen_at == hermes.clock()
    await hermes.submit(pickup="Building 3")
    assert (await hermes.request_trip(robot))["leg"] == {"kind": "pickup", "to": "B3"}
    other = hermes.add_robot("r2", home="B5")
    wrong = await hermes.client.post(other.path("request_trip"), json={}, headers=robot.headers)
    assert wrong.status_code == 403


async def test_reports_arriving_together_are_each_answered_and_stored(hermes):
    fleet = [hermes.add_robot(f"r{i}") for i in range(12)]
    body = {"layer": "intersection", "battery": 0.3, "docked": False, "last_beacon": "I1"}
    calls = [hermes.client.post(r.path("state"), json=body, headers=r.headers) for r in fleet]
    calls.append(hermes.client.post(fleet[1].path("state"), json=body, headers=fleet[0].headers))
    answers = await asyncio.gather(*calls)
    assert [a.status_code for a in answers] == [200] * 12 + [403]
    with hermes.db() as session:
        rows = session.scalars(select(Robot).order_by(Robot.id)).all()
    assert {(r.online, r.battery, r.last_beacon, r.previous_beacon) for r in rows} == {
        (True, 0.3, "I1", "B1")
    }
    assert _count(hermes, "state") == 12 and _count(hermes, "robot_online") == 12


async def test_a_robot_coming_back_is_logged_online_before_its_report(hermes):
    robot = hermes.add_robot("r1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    hermes.clock.advance(11.0)  # past the timeout
    assert await hermes.sweep() == 1
    hermes.clock.advance(1.0)
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    row = _robot_row(hermes, robot.id)
    assert row.online is True and row.last_seen_at == hermes.clock()
    with hermes.db() as session:
        kinds = session.scalars(
            select(Event.kind).where(Event.robot_id == robot.id).order_by(Event.id)
        ).all()
    assert kinds[-4:] == ["state", "robot_offline", "robot_online", "state"]
    assert kinds.count("robot_online") == 2


async def test_a_body_in_several_chunks_is_read_whole(hermes):
    robot = hermes.add_robot("r1")
    body = json.dumps({"layer": "intersection", "battery": 0.5, "docked": False}).encode()
    chunks = [body[:7], body[7:20], body[20:]]

    async def stream():
        for chunk in chunks:
            yield chunk

    headers = {**robot.headers, "content-type": "application/json"}
    answer = await hermes.client.post(robot.path("state"), content=stream(), headers=headers)
    assert (answer.status_code, answer.json()) == (200, {"ok": True})
    assert _robot_row(hermes, robot.id).layer == "intersection"


def test_a_batch_s_beacons_go_first_unless_their_robot_reported_before_them(clock):
    kinds = [(1, "state"), (2, "beacon"), (3, "poll"), (1, "beacon"), (4, "beacon"), (5, "state")]
    batch = [
        (Call(robots.record_state, clock(), robot_id=r, beacon=k == "beacon"), k) for r, k in kinds
    ]
    first, rest = beacons_first(batch)
    assert [(c.robot_id, k) for c, k in first] == [(2, "beacon"), (4, "beacon")]
    # robot 1's beacon stays behind its own state report, in the batch's order
    assert [(c.robot_id, k) for c, k in rest] == [(1, "state"), (3, "poll"), (1, "beacon"),
                                                  (5, "state")]  # fmt: skip


_REFUSE = {  # a database fault: any change to one robot's row is refused
    "postgresql": [
        "CREATE FUNCTION refuse_change() RETURNS trigger LANGUAGE plpgsql AS "
        "$$ BEGIN RAISE EXCEPTION 'refused'; END $$",
        "CREATE TRIGGER refuse BEFORE UPDATE ON robots FOR EACH ROW "
        "WHEN (OLD.id = {id}) EXECUTE FUNCTION refuse_change()",
    ],
    "sqlite": [
        "CREATE TRIGGER refuse BEFORE UPDATE ON robots FOR EACH ROW "
        "WHEN OLD.id = {id} BEGIN SELECT RAISE(ABORT, 'refused'); END"
    ],
}


async def test_a_batch_failing_on_one_robot_still_stores_the_others(hermes):
    kept, refused = hermes.add_robot("r1"), hermes.add_robot("r2")
    await hermes.heartbeat(kept)
    await hermes.heartbeat(refused)
    with hermes.db() as session:
        for statement in _REFUSE[hermes.app.state.engine.dialect.name]:
            session.execute(text(statement.format(id=refused.id)))
        session.commit()
    hermes.clock.advance(1.0)
    now, writer = hermes.clock(), hermes.app.state.robot_writer
    report = StateReport(layer="intersection", battery=0.3, docked=False, last_beacon="B1")
    calls = [  # queued in one turn of the loop: written as one batch
        Call(robots.record_state, now, robot_id=r.id, token=r.token, report=report)
        for r in (refused, kept)
    ]
    outcomes = await asyncio.gather(*(writer.run(c) for c in calls), return_exceptions=True)
    assert "refused" in str(outcomes[0]) and outcomes[1] is None
    stored = _robot_row(hermes, kept.id)
    assert (stored.battery, stored.last_seen_at) == (0.3, now)
    assert _robot_row(hermes, refused.id).battery == 0.9
