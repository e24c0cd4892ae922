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
