"""Robots that vanish, server restarts, closed tunnels: every delivery stays accounted for."""

from __future__ import annotations

import asyncio
import contextlib

import httpx
import pytest
from sqlalchemy import select

from server.app import create_app
from server.models import Event, Trip
from tests.server.test_bad_input import assert_error


async def _robot_on_pickup_leg(hermes, name="r1", home="B1"):
    robot = hermes.add_robot(name, home=home)
    await hermes.heartbeat(robot, docked=True, last_beacon=home)
    delivery = await hermes.submit(pickup="Building 2", destination="Building 4")
    start = await hermes.request_trip(robot)
    assert start["instruction"] == "start"
    return robot, delivery, start


async def test_a_silent_robot_goes_offline_and_its_mail_goes_back_to_the_queue(hermes):
    robot, delivery, start = await _robot_on_pickup_leg(hermes)
    await hermes.beacon(robot, "I1")
    hermes.clock.advance(9.0)
    assert await hermes.sweep() == 0
    listing = await hermes.client.get("/api/v1/robots", headers=hermes.staff)
    assert listing.json()[0]["online"] is True  # within the 10 s timeout
    hermes.clock.advance(2.0)
    listing = await hermes.client.get("/api/v1/robots", headers=hermes.staff)
    assert listing.json()[0]["online"] is True  # a read changes nothing: the sweep does
    assert await hermes.sweep() == 1
    listing = await hermes.client.get("/api/v1/robots", headers=hermes.staff)
    assert listing.json()[0]["online"] is False and listing.json()[0]["state"] == "offline"
    after = await hermes.delivery(delivery["id"])
    assert after["status"] == "queued" and after["robot_id"] is None
    assert "offline" in after["reason"]
    assert [s["status"] for s in after["steps"]][-1] == "queued"
    with hermes.db() as session:
        trip = session.get(Trip, int(start["trip_id"]))
        assert trip.status == "aborted" and "offline" in trip.reason
        kinds = session.scalars(select(Event.kind).where(Event.robot_id == robot.id)).all()
        assert "robot_offline" in kinds


async def test_a_robot_that_comes_back_is_idle_and_can_take_the_mail_again(hermes):
    robot, delivery, _start = await _robot_on_pickup_leg(hermes)
    hermes.clock.advance(30.0)
    await hermes.sweep()
    assert (await hermes.beacon(robot, "I1"))["instruction"] == "none"  # its trip is gone
    me = (await hermes.client.get(f"/api/v1/robots/{robot.id}", headers=hermes.staff)).json()
    assert me["online"] is True and me["state"] == "idle" and me["trip_id"] is None
    again = await hermes.request_trip(robot)
    assert again["instruction"] == "start" and again["leg"] == {"kind": "pickup", "to": "B2"}
    assert (await hermes.delivery(delivery["id"]))["status"] == "assigned"


async def test_the_background_sweep_finds_silent_robots(settings, clock):
    from tests.server.conftest import load_test_maze

    fast = settings.model_copy(update={"background_sweep": True, "sweep_interval_s": 0.01})
    app = create_app(fast, clock=clock)
    async with app.router.lifespan_context(app):
        load_test_maze(app, clock)
        robot = _make_robot(app, clock)
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://h") as client:
            body = {"layer": "idle", "battery": 1.0, "docked": True}
            await client.post(
                f"/api/v1/robots/{robot[0]}/state",
                json=body,
                headers={"Authorization": f"Bearer {robot[1]}"},
            )
        assert _online(app, robot[0])
        clock.advance(60.0)
        async with asyncio.timeout(10):  # no request is made: the sweep's task finds it
            while _online(app, robot[0]):
                await asyncio.sleep(0.01)


def _make_robot(app, clock):
    from server.services import robots

    with app.state.session_factory() as session:
        row, token = robots.create_robot(session=session, name="bg", home="B1", now=clock())
        return row.id, token


def _online(app, robot_id):
    from server.models import Robot

    with app.state.session_factory() as session:
        return session.get(Robot, robot_id).online


async def test_a_restart_loses_nothing(settings, clock):
    from tests.server.conftest import Hermes, load_test_maze

    first = create_app(settings, clock=clock)
    async with first.router.lifespan_context(first):
        load_test_maze(first, clock)
        hermes = await _hermes(first, clock, Hermes)
        robot, delivery, start = await _robot_on_pickup_leg(hermes)
        assert (await hermes.beacon(robot, "I1"))["instruction"] == "l_turn"
        await hermes.client.aclose()
    second = create_app(settings, clock=clock)
    async with second.router.lifespan_context(second):
        hermes = await _hermes(second, clock, Hermes)
        assert await hermes.request_trip(robot) == start
        assert (await hermes.beacon(robot, "B2"))["instruction"] == "dock"
        assert (await hermes.delivery(delivery["id"]))["status"] == "picking_up"
        await hermes.client.aclose()


async def _hermes(app, clock, cls):
    from server.services import staff

    with app.state.session_factory() as session:
        _row, key = staff.create_api_key(
            session=session, name=f"k{id(app)}", admin=True, now=clock()
        )
    client = httpx.AsyncClient(transport=httpx.ASGITransport(app=app), base_url="http://h")
    return cls(app, client, clock, key)


async def test_closing_a_tunnel_refuses_deliveries_it_disconnects(hermes):
    tunnels = (await hermes.client.get("/api/v1/map", headers=hermes.staff)).json()["tunnels"]
    spine = next(t for t in tunnels if {t["a"], t["b"]} == {"I1", "I2"})
    closed = await hermes.staff_post(f"/api/v1/map/tunnels/{spine['id']}/close")
    assert closed.json()["open"] is False
    body = {"sender": "a", "recipient": "b", "pickup": "Building 2", "destination": "Building 4"}
    error = assert_error(
        await hermes.staff_post("/api/v1/deliveries", body), 422, "no_route", "destination"
    )
    assert "Building 2" in error["message"] and "Building 4" in error["message"]
    await hermes.staff_post(f"/api/v1/map/tunnels/{spine['id']}/open")
    assert (await hermes.staff_post("/api/v1/deliveries", body)).status_code == 201
    assert_error(await hermes.staff_post("/api/v1/map/tunnels/999/close"), 404)


async def test_a_tunnel_closed_mid_trip_fails_the_delivery_with_the_reason(hermes):
    robot, delivery, start = await _robot_on_pickup_leg(hermes)
    await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/cancel")  # not this one
    delivery = await hermes.submit(pickup="Building 1", destination="Building 4")
    await hermes.heartbeat(robot, docked=True, last_beacon="B1")
    assert (await hermes.request_trip(robot))["instruction"] == "none"  # awaiting load at B1
    await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/loaded")
    tunnels = (await hermes.client.get("/api/v1/map", headers=hermes.staff)).json()["tunnels"]
    spine = next(t for t in tunnels if {t["a"], t["b"]} == {"I1", "I2"})
    await hermes.staff_post(f"/api/v1/map/tunnels/{spine['id']}/close")
    answer = await hermes.beacon(robot, "I1")
    assert answer["instruction"] == "none"
    after = await hermes.delivery(delivery["id"])
    assert after["status"] == "failed" and "no open route from I1 to B4" in after["reason"]


async def test_an_off_route_robot_is_replanned(hermes):
    robot, _delivery, _start = await _robot_on_pickup_leg(hermes, home="B5")
    assert (await hermes.beacon(robot, "I2"))["instruction"] == "l_turn"  # from B5, south to I1
    wrong = await hermes.beacon(robot, "B4")  # went north instead
    assert (wrong["instruction"], wrong["next"]) == ("u_turn", "I2")
    assert (await hermes.beacon(robot, "I2"))["instruction"] == "forward"  # from B4, on to I1
    assert (await hermes.beacon(robot, "I1"))["instruction"] == "forward"
    with hermes.db() as session:
        replans = session.scalars(select(Event).where(Event.kind == "replanned")).all()
        assert replans[0].data["route"] == ["B4", "I2", "I1", "B2"]


async def test_robot_events_are_logged(hermes):
    robot = hermes.add_robot("r1")
    await hermes.robot_call(robot, "events", {"type": "bumped", "node": "I1", "detail": "front"})
    await hermes.robot_call(robot, "events", {"type": "error", "detail": "lidar timeout"})
    with hermes.db() as session:
        events = session.scalars(select(Event).where(Event.source == "robot")).all()
    assert [e.kind for e in events] == ["robot_bumped", "robot_error"]
    assert events[1].data["detail"] == "lidar timeout"


@contextlib.asynccontextmanager
async def _maze_app(path, clock, sqlite_template, **settings):
    """The app on a copy of the migrated SQLite file with these settings, the test maze and one
    robot: (app, client, robot id, its token)."""
    import shutil

    from server.settings import Settings
    from tests.server.conftest import load_test_maze

    shutil.copyfile(sqlite_template, path)
    config = Settings(database_url=f"sqlite:///{path}", background_sweep=False, **settings)
    app = create_app(config, clock=clock)
    async with app.router.lifespan_context(app):
        load_test_maze(app, clock)
        robot_id, token = _make_robot(app, clock)
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://h") as client:
            yield app, client, robot_id, token


async def test_a_database_that_stays_busy_is_a_503_not_a_crash(tmp_path, clock, sqlite_template):
    busy = _maze_app(tmp_path / "busy.db", clock, sqlite_template, sqlite_busy_timeout_ms=200)
    async with busy as (app, client, robot_id, token):
        with app.state.session_factory() as holder:
            holder.execute(select(Event.id)).all()  # holds SQLite's one connection
            response = await client.post(
                f"/api/v1/robots/{robot_id}/beacon",
                json={"beacon": "I1"},
                headers={"Authorization": f"Bearer {token}"},
            )
    assert_error(response, 503, "database_busy")
    assert response.headers["retry-after"] == "1"


async def test_the_map_cache_sees_a_closed_tunnel_within_its_recheck_time(hermes):
    from server.services.maps import MapCache

    now = [0.0]
    cache = MapCache(recheck_s=1.0, monotonic=lambda: now[0])
    with hermes.db() as session:
        before = cache.view(session)
    assert before.topology.route("B2", "B4") is not None
    tunnels = (await hermes.client.get("/api/v1/map", headers=hermes.staff)).json()["tunnels"]
    spine = next(t for t in tunnels if {t["a"], t["b"]} == {"I1", "I2"})
    await hermes.staff_post(f"/api/v1/map/tunnels/{spine['id']}/close")
    with hermes.db() as session:
        now[0] = 0.9
        assert cache.view(session) is before  # checked less than a second ago
        now[0] = 1.5
        assert cache.view(session, stale_s=5.0) is before  # a beacon leaves the check to others
        after = cache.view(session)
        assert after.key[1] == before.key[1] + 1 and after.topology.route("B2", "B4") is None
        assert cache.view(session, stale_s=5.0) is after


async def test_a_full_queue_of_robot_calls_is_a_503_with_retry_after(
    tmp_path, clock, sqlite_template
):
    """Past `robot_calls_waiting` queued calls the server is overloaded: it says so at once
    (503, the error body, `Retry-After`), and the calls it took are answered once it can."""
    full = _maze_app(tmp_path / "full.db", clock, sqlite_template, robot_calls_waiting=1)
    async with full as (app, client, robot_id, token):
        body, headers = (
            {"layer": "idle", "battery": 1.0, "docked": True},
            {"Authorization": f"Bearer {token}"},
        )
        holder = app.state.session_factory()
        holder.execute(select(Event.id)).all()  # holds SQLite's one connection
        calls = [
            asyncio.create_task(
                client.post(f"/api/v1/robots/{robot_id}/state", json=body, headers=headers)
            )
            for _ in range(5)
        ]
        async with asyncio.timeout(10):  # the writer holds one, one may wait
            while sum(call.done() for call in calls) < 3:
                await asyncio.sleep(0.01)
        holder.close()
        answers = await asyncio.gather(*calls)
    refused = [a for a in answers if a.status_code == 503]
    taken = [a for a in answers if a.status_code == 200]  # one or two: the writer's, the queue's
    assert len(refused) >= 3 and 1 <= len(taken) == 5 - len(refused)
    for answer in refused:
        assert_error(answer, 503, "busy")
        assert answer.headers["retry-after"] == "1"


@pytest.mark.postgres
async def test_a_database_that_cannot_be_reached_is_a_503_not_a_500(clock):
    from server.settings import Settings

    unreachable = "postgresql+psycopg://postgres@127.0.0.1:1/hermes"  # nothing listens there
    app = create_app(Settings(database_url=unreachable, background_sweep=False), clock=clock)
    async with app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://h") as client:
            robot = await client.post(
                "/api/v1/robots/1/beacon",
                json={"beacon": "I1"},
                headers={"Authorization": "Bearer x"},
            )
            staff = await client.get("/api/v1/robots", headers={"Authorization": "Bearer hk_x"})
    for response in (robot, staff):
        assert_error(response, 503, "database_busy")
        assert response.headers["retry-after"] == "1"


@pytest.mark.parametrize(
    "db_url", [pytest.param("postgres", marks=pytest.mark.postgres)], indirect=True
)
async def test_connections_lost_in_a_database_restart_are_replaced(hermes, db_url):
    from tests.server.conftest import pg_admin

    robot = hermes.add_robot("r1")
    await hermes.heartbeat(robot)
    database = db_url.rsplit("/", 1)[1]
    pg_admin(  # what a restart of the database does to every connection the app holds
        "SELECT pg_terminate_backend(pid) FROM pg_stat_activity "
        f"WHERE datname = '{database}' AND pid <> pg_backend_pid()"
    )
    assert (await hermes.beacon(robot, "I1"))["instruction"] == "none"
    listing = await hermes.client.get("/api/v1/robots", headers=hermes.staff)
    assert listing.status_code == 200 and listing.json()[0]["last_beacon"] == "I1"
