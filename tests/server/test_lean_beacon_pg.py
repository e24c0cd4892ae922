"""PostgreSQL's lean beacon reads and writes in two autocommit statements: the write stores the
move only if the robot and its leg are still as read, and otherwise writes nothing (the full
path answers). SQLite reads and writes in one transaction that holds the database."""

from __future__ import annotations

import pytest
from sqlalchemy import func, select, update

from server.models import Event, Leg, Robot
from server.services.lean_beacon import _READ
from server.services.lean_beacon_pg import write_beacon
from server.services.staff import hash_token

pytestmark = pytest.mark.parametrize(
    "db_url", [pytest.param("postgres", marks=pytest.mark.postgres)], indirect=True
)


async def _robot_on_its_way(hermes):
    """A robot at I1 on its pickup leg to B2 (its next beacon: B2, where it docks)."""
    robot = hermes.add_robot("r1", home="B1")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    delivery = await hermes.submit(pickup="Building 2", destination="Building 4")
    assert (await hermes.request_trip(robot))["instruction"] == "start"
    assert (await hermes.beacon(robot, "I1"))["instruction"] == "l_turn"
    return robot, delivery


def _read(connection, robot) -> dict:
    params = {"p_id": robot.id, "p_token_hash": hash_token(robot.token)}
    return dict(connection.execute(_READ, params).mappings().one())


def _write(connection, was: dict, now) -> dict | None:
    """The write of a beacon at B2: the robot docks there."""
    leg = (was["leg_id"], ["B2"], "docking") if was["leg_id"] is not None else None
    return write_beacon(
        connection,
        was=was,
        values={"beacon": "B2", "previous": "I1", "watch": leg is not None},
        leg=leg,
        entries=[("robot", "beacon", {"beacon": "B2"})],
        now=now,
    )


def _beacons_logged(hermes) -> int:
    with hermes.db() as session:
        return session.scalar(select(func.count()).where(Event.kind == "beacon"))


async def test_a_robot_changed_since_the_read_is_not_written(hermes):
    robot, delivery = await _robot_on_its_way(hermes)
    engine = hermes.app.state.engine
    with engine.connect().execution_options(isolation_level="AUTOCOMMIT") as connection:
        was = _read(connection, robot)
        assert was["leg_status"] == "active"
        cancelled = await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/cancel")
        assert cancelled.status_code == 200  # the trip ends: the robot has no leg now
        logged = _beacons_logged(hermes)
        assert _write(connection, was, hermes.clock()) is None
        assert _beacons_logged(hermes) == logged
        with hermes.db() as session:
            assert session.get(Robot, robot.id).last_beacon == "I1"
            leg = session.scalars(select(Leg).where(Leg.id == was["leg_id"])).one()
            assert leg.status != "docking"
        fresh = _read(connection, robot)  # read again, the same write goes through
        stored = _write(connection, fresh, hermes.clock())
        assert stored is not None and stored["last_beacon"] == "B2"
        assert _beacons_logged(hermes) == logged + 1


async def test_a_leg_changed_since_the_read_is_not_written(hermes):
    robot, _delivery = await _robot_on_its_way(hermes)
    engine = hermes.app.state.engine
    with engine.connect().execution_options(isolation_level="AUTOCOMMIT") as connection:
        was = _read(connection, robot)
        with hermes.db() as session:
            session.execute(update(Leg).where(Leg.id == was["leg_id"]).values(route=["I1", "B3"]))
            session.commit()
        assert _write(connection, was, hermes.clock()) is None
        with hermes.db() as session:
            assert session.get(Robot, robot.id).last_beacon == "I1"
            assert session.get(Leg, was["leg_id"]).route == ["I1", "B3"]
        stored = _write(connection, _read(connection, robot), hermes.clock())
        assert stored is not None and stored["watch_state"] is True
        with hermes.db() as session:
            leg = session.get(Leg, was["leg_id"])
            assert (leg.status, leg.route) == ("docking", ["B2"])


def _statements(app):
    """The SQL the app runs from now on, on its engine and on the beacons' own (a list that
    fills as it runs)."""
    from sqlalchemy import event

    seen: list[str] = []
    for engine in (app.state.engine, app.state.beacons.engine.sync_engine):
        event.listen(engine, "before_cursor_execute", lambda *args: seen.append(args[2].strip()))
    return seen


async def _robot_at_i2(hermes):
    """A robot from B3 bound for B5 (I1, I2, B5) whose beacon at I2 took the lean path: its
    first move (I1) is watched, so it took the full path."""
    robot = hermes.add_robot("r1", home="B3")
    await hermes.heartbeat(robot, docked=True, last_beacon="B3")
    delivery = await hermes.submit(pickup="Building 5", destination="Building 4")
    assert (await hermes.request_trip(robot))["instruction"] == "start"
    await hermes.beacon(robot, "I1")
    assert (await hermes.beacon(robot, "I2"))["next"] == "B5"
    return robot, delivery


def _beacon_sql(seen: list[str]) -> list[str]:
    """The first word of each statement of the lean beacon (its read, its write)."""
    return [sql.split()[0] for sql in seen if "beacon" in sql]


async def test_the_next_beacon_is_written_without_a_read(hermes):
    robot, _delivery = await _robot_at_i2(hermes)
    seen = _statements(hermes.app)
    assert (await hermes.beacon(robot, "B5"))["instruction"] == "dock"
    assert _beacon_sql(seen) == ["WITH"]  # the write alone: no read before it
    with hermes.db() as session:
        assert session.get(Robot, robot.id).last_beacon == "B5"


async def test_a_robot_changed_behind_the_lean_path_is_read_again(hermes):
    robot, delivery = await _robot_at_i2(hermes)
    cancelled = await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/cancel")
    assert cancelled.status_code == 200  # its trip ended: what the lean path knew is stale
    seen = _statements(hermes.app)
    answer = await hermes.beacon(robot, "B5")
    assert answer == {"instruction": "none", "node": "B5", "next": None, "trip_id": None}
    assert _beacon_sql(seen) == ["WITH", "SELECT", "WITH"]  # refused, read, written
    with hermes.db() as session:
        moved = session.get(Robot, robot.id)
        assert (moved.last_beacon, moved.previous_beacon, moved.trip_id) == ("B5", "I2", None)


def _threads_of_beacon_sql(app) -> list[int]:
    """The thread of each lean beacon statement from now on, on the beacons' own engine."""
    import threading

    from sqlalchemy import event

    seen: list[int] = []

    def record(_conn, _cursor, sql, *_args):
        if "beacon" in sql:
            seen.append(threading.get_ident())

    event.listen(app.state.beacons.engine.sync_engine, "before_cursor_execute", record)
    return seen


async def test_a_beacon_is_stored_on_the_event_loop_s_own_thread(hermes):
    import threading

    robot, _delivery = await _robot_at_i2(hermes)
    threads = _threads_of_beacon_sql(hermes.app)
    assert (await hermes.beacon(robot, "B5"))["instruction"] == "dock"
    assert threads == [threading.get_ident()]  # no hand-off to a writer thread and back


def _kill_beacon_connections(hermes) -> int:
    """Ends the server side of the beacons' connections, as a database restart would."""
    from sqlalchemy import text

    from server.beacons_pg import APPLICATION_NAME

    with hermes.db() as session:
        killed = session.execute(
            text(
                "SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
                "WHERE application_name = :name AND datname = current_database()"
            ),
            {"name": APPLICATION_NAME},
        ).all()
    return len(killed)


async def test_a_beacon_on_a_lost_connection_is_answered_on_a_new_one(hermes):
    robot, _delivery = await _robot_at_i2(hermes)
    assert _kill_beacon_connections(hermes) >= 1
    logged = _beacons_logged(hermes)
    answer = await hermes.beacon(robot, "B5")  # its connection is dead: it takes a new one
    assert answer["instruction"] == "dock"
    assert _beacons_logged(hermes) == logged + 1  # the report logged once
    with hermes.db() as session:
        assert session.get(Robot, robot.id).last_beacon == "B5"


def _beacon_backends(hermes) -> set[int]:
    """The server processes behind the beacons' connections."""
    from sqlalchemy import text

    from server.beacons_pg import APPLICATION_NAME

    with hermes.db() as session:
        return set(
            session.scalars(
                text(
                    "SELECT pid FROM pg_stat_activity "
                    "WHERE application_name = :name AND datname = current_database()"
                ),
                {"name": APPLICATION_NAME},
            )
        )


async def test_an_unknown_beacon_is_refused_and_its_connection_kept(hermes):
    robot, _delivery = await _robot_at_i2(hermes)
    before = _beacon_backends(hermes)
    response = await hermes.client.post(
        robot.path("beacon"), json={"beacon": "NOWHERE"}, headers=robot.headers
    )
    assert response.status_code == 422 and response.json()["error"]["code"] == "unknown_beacon"
    assert (await hermes.beacon(robot, "B5"))["instruction"] == "dock"
    assert _beacon_backends(hermes) == before  # the robot's mistake cost no connection


async def test_closing_does_not_wait_past_its_timeout_for_a_beacon_still_running(hermes):
    import asyncio

    beacons = hermes.app.state.beacons
    await beacons._idle.get()  # held, as by a beacon whose database stopped answering
    # it returns after its own 0.05 s (the 5 s bound only turns a hang into a failure)
    await asyncio.wait_for(beacons.close(timeout_s=0.05), timeout=5)
