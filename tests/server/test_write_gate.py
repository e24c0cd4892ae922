"""The gate SQLite's writers share: threads block, the event loop awaits and goes first, and
SQLite's lean writer on the loop never blocks the loop while a worker thread writes."""

from __future__ import annotations

import asyncio
import threading
import time

import pytest
from sqlalchemy import text

from server.models import Event, Robot
from server.write_gate import WriteGate, guard_pool


async def _in_thread(action) -> threading.Thread:
    thread = threading.Thread(target=action, daemon=True)
    thread.start()
    return thread


async def test_a_waiting_loop_writer_goes_before_a_waiting_thread():
    gate, order = WriteGate(asyncio.get_running_loop()), []
    gate.acquire_blocking()  # held by "a worker" (this thread, which is not blocked)

    def thread_writer() -> None:
        gate.acquire_blocking()
        order.append("thread")
        gate.release()

    thread = await _in_thread(thread_writer)
    await asyncio.sleep(0.05)  # the thread is waiting
    loop_writer = asyncio.create_task(gate.acquire())
    await asyncio.sleep(0)  # the loop writer is waiting too
    gate.release()
    await loop_writer
    order.append("loop")
    await asyncio.sleep(0.05)
    assert order == ["loop"]  # the thread still waits while the loop writes
    gate.release()
    await asyncio.to_thread(thread.join, 5)
    assert order == ["loop", "thread"]


async def test_a_loop_writer_that_times_out_leaves_the_gate_working():
    gate = WriteGate(asyncio.get_running_loop())
    gate.acquire_blocking()
    with pytest.raises(TimeoutError):
        await gate.acquire(timeout_s=0.05)
    gate.release()
    await asyncio.wait_for(gate.acquire(), 1)  # free again, and no one was handed it meanwhile
    gate.release()
    await asyncio.to_thread(gate.acquire_blocking)
    gate.release()


async def test_the_loop_thread_blocking_on_the_gate_is_served_before_its_own_waiters():
    """Code on the loop's thread that uses the pool (a test's setup) cannot wait behind a loop
    writer, which cannot run until it returns: it gets the gate first."""
    gate = WriteGate(asyncio.get_running_loop())
    held = threading.Event()

    def worker() -> None:
        gate.acquire_blocking()
        held.set()
        time.sleep(0.1)
        gate.release()

    thread = await _in_thread(worker)
    await asyncio.to_thread(held.wait, 5)
    loop_writer = asyncio.create_task(gate.acquire())
    await asyncio.sleep(0)
    gate.acquire_blocking()  # on the loop's thread: blocks until the worker lets go
    assert not loop_writer.done()
    gate.release()
    await asyncio.wait_for(loop_writer, 1)
    gate.release()
    await asyncio.to_thread(thread.join, 5)


async def test_a_pool_checkout_holds_the_gate_until_checkin(tmp_path):
    from server.db import make_engine

    engine = make_engine(f"sqlite:///{tmp_path / 'gate.db'}")
    gate = WriteGate(asyncio.get_running_loop())
    guard_pool(engine, gate)
    with engine.connect() as connection:
        connection.execute(text("SELECT 1"))
        with pytest.raises(TimeoutError):
            await gate.acquire(timeout_s=0.05)
    await asyncio.wait_for(gate.acquire(), 1)
    gate.release()
    engine.dispose()


@pytest.mark.parametrize("db_url", ["sqlite"], indirect=True)
async def test_a_heartbeat_waits_for_a_worker_s_transaction_without_blocking_the_loop(hermes):
    robot = hermes.add_robot("r1")
    await hermes.heartbeat(robot)  # online: the next one takes the lean path
    hermes.clock.advance(1.0)
    released, ticks = threading.Event(), []

    def worker_transaction() -> None:  # a full-path call holding SQLite's writer
        with hermes.db() as session:
            session.execute(
                text("UPDATE robots SET battery = 0.5 WHERE id = :id"), {"id": robot.id}
            )
            released.wait(5)
            session.commit()

    async def ticker() -> None:
        while not released.is_set():
            ticks.append(time.monotonic())
            await asyncio.sleep(0.01)

    worker = await _in_thread(worker_transaction)
    await asyncio.sleep(0.05)
    beat = asyncio.create_task(hermes.heartbeat(robot, battery=0.7))
    counting = asyncio.create_task(ticker())
    await asyncio.sleep(0.2)
    assert not beat.done()  # it waits for the worker's transaction...
    assert len(ticks) >= 5  # ...while the loop goes on answering others
    released.set()
    assert await asyncio.wait_for(beat, 5) == {"ok": True}
    await counting
    await asyncio.to_thread(worker.join, 5)
    with hermes.db() as session:
        assert session.get(Robot, robot.id).battery == 0.7  # after the worker's 0.5


@pytest.mark.parametrize("db_url", ["sqlite"], indirect=True)
async def test_a_write_lock_held_by_another_process_sends_the_report_to_the_full_path(
    hermes, db_url
):
    import sqlite3

    robot = hermes.add_robot("r1")
    await hermes.heartbeat(robot)
    hermes.clock.advance(1.0)
    other = sqlite3.connect(
        db_url.removeprefix("sqlite:///"), isolation_level=None, check_same_thread=False
    )
    other.execute("BEGIN IMMEDIATE")  # a `hermes` command writing to the same file

    def let_go() -> None:
        time.sleep(0.3)
        other.execute("COMMIT")

    letting_go = await _in_thread(let_go)
    assert await hermes.heartbeat(robot, battery=0.4) == {"ok": True}
    await asyncio.to_thread(letting_go.join, 5)
    other.close()
    with hermes.db() as session:
        assert session.get(Robot, robot.id).battery == 0.4
        logged = session.query(Event).filter_by(robot_id=robot.id, kind="state").count()
    assert logged == 2
