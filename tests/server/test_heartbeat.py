"""The heartbeat's lean path stores exactly what the full path would; watched robots skip it."""

from __future__ import annotations

from sqlalchemy import func, select

from server.models import Event, Robot


def _robot_row(hermes, robot_id):
    with hermes.db() as session:
        return session.get(Robot, robot_id)


async def test_heartbeats_update_the_row_and_the_log(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")  # comes online: full path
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


async def test_a_robot_leaving_for_a_pickup_is_watched_until_it_moves(hermes):
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    delivery = await hermes.submit(pickup="Building 2")
    await hermes.request_trip(robot)
    assert _robot_row(hermes, robot.id).watch_state is True
    await hermes.heartbeat(robot, docked=False, last_beacon="B1")
    assert (await hermes.delivery(delivery["id"]))["status"] == "picking_up"
    assert _robot_row(hermes, robot.id).watch_state is False
    await hermes.beacon(robot, "I1")
    assert (await hermes.beacon(robot, "B2"))["instruction"] == "dock"
    assert _robot_row(hermes, robot.id).watch_state is True  # its docking report matters
    await hermes.heartbeat(robot, docked=True, last_beacon="B2")
    assert (await hermes.delivery(delivery["id"]))["status"] == "awaiting_load"
    assert _robot_row(hermes, robot.id).watch_state is False


async def test_the_lean_path_refuses_what_it_cannot_judge(hermes):
    one, two = hermes.add_robot("r1"), hermes.add_robot("r2")
    await hermes.heartbeat(one)
    await hermes.heartbeat(two)
    body = {"layer": "x", "battery": 0.1, "docked": False}
    wrong = await hermes.client.post(two.path("state"), json=body, headers=one.headers)
    assert wrong.status_code == 403
    unknown = await hermes.client.post(
        one.path("state"), json={**body, "last_beacon": "Q"}, headers=one.headers
    )
    assert unknown.status_code == 422 and unknown.json()["error"]["field"] == "last_beacon"
    with hermes.db() as session:
        assert session.get(Robot, two.id).battery == 0.9
        assert (
            session.scalar(select(func.count()).select_from(Event).where(Event.kind == "state"))
            == 2
        )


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


async def test_a_batch_of_state_reports_is_stored_in_one_go(hermes):
    from server.protocol import StateReport
    from server.services.heartbeat import store_states

    online, offline, other = (hermes.add_robot(f"r{i}") for i in range(3))
    await hermes.heartbeat(online)
    await hermes.heartbeat(other)
    report = StateReport(layer="intersection", battery=0.3, docked=False, last_beacon="I1")
    now = hermes.clock()
    batch = [(online.id, online.token, report, now), (offline.id, offline.token, report, now)]
    batch.append((other.id, online.token, report, now))  # another robot's token
    with hermes.db() as session:
        stored = store_states(session.connection(), batch)
        session.commit()
    assert sorted(stored) == [online.id, offline.id]  # the wrong token needs the full path
    assert (stored[online.id]["last_beacon"], stored[online.id]["previous_beacon"]) == ("I1", "B1")
    assert stored[offline.id]["online"] is True  # an idle robot is back, as the full path does
    with hermes.db() as session:
        logged = session.scalars(select(Event).where(Event.kind == "state").order_by(Event.id))
        last_two = {(e.robot_id, e.data["battery"]) for e in list(logged)[-2:]}
        assert last_two == {(online.id, 0.3), (offline.id, 0.3)}
        assert session.get(Robot, other.id).battery == 0.9


async def test_a_robot_coming_back_on_the_lean_path_is_logged_as_the_full_path_logs_it(hermes):
    robot = hermes.add_robot("r1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")  # the first time: online
    hermes.clock.advance(11.0)  # past the timeout
    listed = await hermes.client.get("/api/v1/robots", headers=hermes.staff)
    assert listed.json()[0]["online"] is False
    hermes.clock.advance(1.0)
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")  # back: the lean path
    row = _robot_row(hermes, robot.id)
    assert row.online is True and row.last_seen_at == hermes.clock()
    with hermes.db() as session:
        kinds = session.scalars(
            select(Event.kind).where(Event.robot_id == robot.id).order_by(Event.id)
        ).all()
    assert kinds[-4:] == ["state", "robot_offline", "robot_online", "state"]
    assert kinds.count("robot_online") == 2


async def test_idle_polls_in_a_batch_answer_only_idle_online_robots(hermes):
    from server.services.heartbeat import idle_polls

    idle, offline = hermes.add_robot("r1"), hermes.add_robot("r2")
    await hermes.heartbeat(idle)
    hermes.clock.advance(3.0)
    now = hermes.clock()
    with hermes.db() as session:
        answered = idle_polls(
            session.connection(), [(idle.id, idle.token, now), (offline.id, offline.token, now)]
        )
        session.commit()
    assert answered == {idle.id}
    assert _robot_row(hermes, idle.id).last_seen_at == now


def test_a_batch_is_cut_where_a_robot_reports_twice():
    from types import SimpleNamespace

    from server.heartbeat_batch import _segments

    items = [SimpleNamespace(robot_id=r) for r in (1, 2, 1, 3, 3, 2)]
    segments = [[item.robot_id for item in s] for s in _segments(items)]
    assert segments == [[1, 2], [1, 3], [3, 2]]


def test_a_batch_s_beacons_go_first_unless_their_robot_reported_before_them():
    from types import SimpleNamespace

    from server.heartbeat_batch import beacons_first

    kinds = [(1, "state"), (2, "beacon"), (3, "poll"), (1, "beacon"), (4, "beacon"), (5, "state")]
    items = [SimpleNamespace(robot_id=r, kind=k) for r, k in kinds]
    first, rest = beacons_first(items)
    assert [(i.robot_id, i.kind) for i in first] == [(2, "beacon"), (4, "beacon")]
    # robot 1's beacon stays behind its own state report, in the batch's order
    assert [(i.robot_id, i.kind) for i in rest] == [(1, "state"), (3, "poll"), (1, "beacon"),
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


async def test_a_batch_failing_part_way_answers_each_request_with_what_stands(hermes):
    """PostgreSQL's batch statements stand alone (autocommit): a state stored before the failing
    statement stays stored and its request hears so. SQLite's batch is one transaction: nothing
    of it stands, and every request hears the error."""
    import asyncio

    from sqlalchemy import text
    from sqlalchemy.exc import DBAPIError

    from server.heartbeat_batch import Pending
    from server.protocol import StateReport

    kept, refused = hermes.add_robot("r1"), hermes.add_robot("r2")
    await hermes.heartbeat(kept)
    await hermes.heartbeat(refused)  # both online and idle, with nothing queued
    dialect = hermes.app.state.engine.dialect.name
    with hermes.db() as session:
        for statement in _REFUSE[dialect]:
            session.execute(text(statement.format(id=refused.id)))
        session.commit()
    hermes.clock.advance(1.0)
    now, loop = hermes.clock(), asyncio.get_running_loop()
    report = StateReport(layer="intersection", battery=0.3, docked=False, last_beacon="B1")
    batch = [  # the state is stored first, then the idle poll's statement touches r2: refused
        Pending("state", kept.id, kept.token, report, now, loop.create_future()),
        Pending("poll", refused.id, refused.token, None, now, loop.create_future()),
    ]
    writer = hermes.app.state.heartbeats
    if dialect == "postgresql":
        await asyncio.to_thread(writer._write, batch)  # its thread is idle
    else:
        await writer.write_now(batch)
    state, poll = await asyncio.gather(*(item.future for item in batch), return_exceptions=True)
    assert isinstance(poll, DBAPIError) and "refused" in str(poll)
    stored = _robot_row(hermes, kept.id)
    if dialect == "postgresql":
        assert state is True and (stored.battery, stored.last_seen_at) == (0.3, now)
    else:
        assert isinstance(state, DBAPIError) and stored.battery == 0.9
