"""The live stream across server processes: two apps on one PostgreSQL database share it."""

from __future__ import annotations

import asyncio
import json
import logging

import httpx
import psycopg
import pytest

from server.app import create_app
from server.runtime.fanout import MAX_PAYLOAD, StreamFanout, payloads
from server.runtime.stream import EventBus
from server.services import staff
from server.settings import Settings
from tests.server.conftest import Hermes, load_test_maze

PG_ONLY = pytest.mark.parametrize(
    "db_url", [pytest.param("postgres", marks=pytest.mark.postgres)], indirect=True
)


def libpq_url(db_url: str) -> str:
    """The libpq address of a test database's URL."""
    return db_url.replace("postgresql+psycopg://", "postgresql://")


async def _next_robot_message(queue, *, layer: str, timeout_s: float = 10.0):
    """The first robot message with that layer (earlier ones go by), within the deadline."""
    async with asyncio.timeout(timeout_s):
        while (message := await queue.get())[0] != "robot" or message[1]["layer"] != layer:
            pass
    return message


def test_payloads_fit_postgres_and_keep_every_message_in_order(caplog):
    messages = [("robot", {"id": i, "note": "x" * 300}) for i in range(100)]
    messages.append(("robot", {"id": 999, "note": "y" * (MAX_PAYLOAD + 1)}))  # too large
    with caplog.at_level(logging.WARNING, logger="server.stream"):
        out = payloads("origin", messages)
    assert len(out) > 1 and all(len(p.encode()) <= MAX_PAYLOAD for p in out)
    carried = [item for p in out for item in json.loads(p)["m"]]
    assert carried == [[kind, data] for kind, data in messages[:100]]
    assert all(json.loads(p)["o"] == "origin" for p in out)
    assert "too large" in caplog.text


@PG_ONLY
async def test_a_malformed_notification_is_ignored_with_a_warning(db_url, caplog):
    bus = EventBus()
    bus.bind(asyncio.get_running_loop())
    queue = bus.subscribe()
    fanout = StreamFanout(db_url, bus, channel="hermes_test_malformed")
    await asyncio.to_thread(fanout.start)
    valid = json.dumps({"o": "elsewhere", "m": [["robot", {"id": 7}]]})
    try:
        with caplog.at_level(logging.WARNING, logger="server.stream"):
            async with await psycopg.AsyncConnection.connect(libpq_url(db_url)) as conn:
                await conn.set_autocommit(True)
                for payload in ("not json", '{"o": "x"}', '{"o": "x", "m": [[1]]}', valid):
                    await conn.execute("SELECT pg_notify('hermes_test_malformed', %s)", (payload,))
            # the valid one comes after the three in order: once it is here, they were read
            assert await asyncio.wait_for(queue.get(), 10) == ("robot", {"id": 7})
    finally:
        await asyncio.to_thread(fanout.close)
    assert queue.empty()
    assert caplog.text.count("malformed notification") == 3


@PG_ONLY
async def test_two_buses_share_messages_and_deliver_their_own_once(db_url):
    loop = asyncio.get_running_loop()
    first, second = EventBus(), EventBus()
    for bus in (first, second):
        bus.bind(loop)
    mine, theirs = first.subscribe(), second.subscribe()
    fanouts = [StreamFanout(db_url, first), StreamFanout(db_url, second)]
    try:
        await asyncio.gather(*(asyncio.to_thread(f.start) for f in fanouts))
        sent = [("robot", {"id": 1, "layer": "docking"}), ("trip", {"id": "t1"})]
        first.publish(sent)
        got = [await asyncio.wait_for(theirs.get(), 10) for _ in sent]
        assert got == sent
        assert [mine.get_nowait() for _ in sent] == sent  # delivered here at once
        # and not a second time when its own notification comes back: notifications arrive in
        # the order they were sent, so its own would come before a marker sent after it
        second.publish([("trip", {"id": "marker"})])
        assert await asyncio.wait_for(mine.get(), 10) == ("trip", {"id": "marker"})
        assert await asyncio.wait_for(theirs.get(), 10) == ("trip", {"id": "marker"})
        assert mine.empty() and theirs.empty()
    finally:
        for f in fanouts:
            await asyncio.to_thread(f.close)


@PG_ONLY
async def test_a_report_to_one_server_process_is_on_the_stream_of_another(db_url, clock):
    settings = Settings(
        database_url=db_url, background_sweep=False, db_pool_size=5, stream_fanout=True
    )
    first, second = create_app(settings, clock=clock), create_app(settings, clock=clock)
    async with first.router.lifespan_context(first), second.router.lifespan_context(second):
        load_test_maze(first, clock)
        with first.state.session_factory() as session:
            _key, secret = staff.create_api_key(session=session, name="t", admin=True, now=clock())
        transport = httpx.ASGITransport(app=first)
        async with httpx.AsyncClient(transport=transport, base_url="http://hermes") as client:
            hermes = Hermes(first, client, clock, secret)
            # the second process's stream has a subscriber, the first's none: the heartbeat
            # must still go out, for the other process
            there = second.state.bus.subscribe()
            robot = hermes.add_robot("r1")
            await hermes.heartbeat(robot, layer="docking", last_beacon="B1")
        remote = await _next_robot_message(there, layer="docking")  # after the creation's
        assert remote[1]["id"] == robot.id and remote[1]["last_beacon"] == "B1"
        here = first.state.bus.subscribe()
        async with httpx.AsyncClient(transport=transport, base_url="http://hermes") as client:
            hermes = Hermes(first, client, clock, secret)
            await hermes.heartbeat(robot, layer="wall_following", last_beacon="B1")
        local = await asyncio.wait_for(here.get(), 10)
        remote = await asyncio.wait_for(there.get(), 10)
        assert local[0] == remote[0] == "robot" and local[1]["layer"] == "wall_following"
        assert json.dumps(remote[1], sort_keys=True) == json.dumps(local[1], sort_keys=True)


async def test_fanout_is_postgres_only(tmp_path, sqlite_template, clock, caplog):
    import shutil

    path = tmp_path / "hermes.db"
    shutil.copyfile(sqlite_template, path)
    settings = Settings(
        database_url=f"sqlite:///{path}", background_sweep=False, stream_fanout=True
    )
    app = create_app(settings, clock=clock)
    with caplog.at_level(logging.WARNING, logger="hermes.server"):
        async with app.router.lifespan_context(app):
            assert app.state.bus.forward is None
    assert "needs PostgreSQL" in caplog.text
