"""Signing in (issue 15, finding 5): an unknown name costs what a wrong password does, and
failed attempts per name and per address are held back (429 with `Retry-After`)."""

from __future__ import annotations

import asyncio
import os
import stat
import threading

import httpx
from argon2 import PasswordHasher
from sqlalchemy import select

from server.migrate import upgrade
from server.models import StaffSession
from server.services import staff

SESSION = "/api/v1/session"


def add_user(hermes, name="ann", password="correct horse"):
    with hermes.db() as session:
        staff.create_user(session=session, name=name, password=password, admin=False,
                          now=hermes.clock())  # fmt: skip


async def sign_in(hermes, name="ann", password="wrong"):
    return await hermes.client.post(SESSION, json={"name": name, "password": password})


async def test_an_unknown_name_is_checked_against_a_hash_like_a_real_one(hermes, monkeypatch):
    add_user(hermes)
    checked = []
    verify = PasswordHasher.verify

    def spy(self, password_hash, password):
        checked.append(password_hash)
        return verify(self, password_hash, password)

    monkeypatch.setattr(PasswordHasher, "verify", spy)
    assert (await sign_in(hermes, name="nobody")).status_code == 401
    assert (await sign_in(hermes, name="ann")).status_code == 401
    unknown, known = checked
    assert unknown.rsplit("$", 2)[0] == known.rsplit("$", 2)[0]  # same algorithm and cost


async def test_passwords_are_checked_on_one_thread_at_the_lowest_priority(hermes, monkeypatch):
    add_user(hermes)
    threads = []
    verify = PasswordHasher.verify

    def spy(self, password_hash, password):
        native = threading.get_native_id()
        nice = os.getpriority(os.PRIO_PROCESS, native)
        threads.append((threading.current_thread().name, native, nice))
        return verify(self, password_hash, password)

    monkeypatch.setattr(PasswordHasher, "verify", spy)
    assert (await sign_in(hermes, name="nobody")).status_code == 401
    assert (await sign_in(hermes, password="correct horse")).status_code == 200
    (name, native, nice), again = threads
    assert again == (name, native, nice)  # the same thread both times
    assert name.startswith("password-check") and native != threading.get_native_id()
    assert nice == 19  # the scheduler's last choice: the robots' threads come first


async def test_no_database_connection_is_held_while_a_password_is_checked(hermes, monkeypatch):
    add_user(hermes)
    held = []
    verify = PasswordHasher.verify

    def spy(self, password_hash, password):
        held.append(hermes.app.state.engine.pool.checkedout())
        return verify(self, password_hash, password)

    monkeypatch.setattr(PasswordHasher, "verify", spy)
    assert (await sign_in(hermes, name="nobody")).status_code == 401
    assert (await sign_in(hermes)).status_code == 401
    assert (await sign_in(hermes, password="correct horse")).status_code == 200
    assert held == [0, 0, 0]  # SQLite has one connection: the robots' writer needs it meanwhile


async def test_failed_attempts_on_a_name_back_off_with_retry_after(hermes):
    add_user(hermes)
    for _ in range(5):
        assert (await sign_in(hermes)).status_code == 401
    held = await sign_in(hermes, password="correct horse")
    assert held.status_code == 429, held.text
    assert held.json()["error"]["code"] == "too_many_attempts"
    assert held.headers["retry-after"] == "1"
    hermes.clock.advance(1)
    assert (await sign_in(hermes)).status_code == 401  # the sixth failure: now 2 s
    assert (await sign_in(hermes, password="correct horse")).headers["retry-after"] == "2"
    hermes.clock.advance(2)
    assert (await sign_in(hermes, password="correct horse")).status_code == 200
    assert (await sign_in(hermes)).status_code == 401  # a success starts the name afresh


async def test_failed_attempts_from_one_address_are_held_back_whatever_the_name(hermes):
    for i in range(20):
        assert (await sign_in(hermes, name=f"guess{i}")).status_code == 401
    held = await sign_in(hermes, name="someone-else")
    assert held.status_code == 429 and int(held.headers["retry-after"]) >= 1


async def test_only_one_password_is_checked_at_a_time(hermes):
    add_user(hermes)
    guard = hermes.app.state.sign_in_guard
    with guard._checking:
        busy = await sign_in(hermes, password="correct horse")
    assert busy.status_code == 429 and busy.headers["retry-after"] == "1"
    assert (await sign_in(hermes, password="correct horse")).status_code == 200


async def test_attempts_beyond_the_one_being_checked_wait_without_reaching_a_check(hermes):
    add_user(hermes)
    guard = hermes.app.state.sign_in_guard
    async with guard._turn:  # as while one check is under way
        waited = await asyncio.gather(*(sign_in(hermes) for _ in range(8)))
    assert [answer.status_code for answer in waited] == [429] * 8
    # none of them was checked, so none counted: the name still has its 5 attempts
    assert [(await sign_in(hermes)).status_code for _ in range(6)] == [401] * 5 + [429]


async def test_a_401_says_how_to_authenticate(hermes):
    response = await hermes.client.get("/api/v1/deliveries")
    assert response.status_code == 401
    assert response.headers["www-authenticate"] == "Bearer"


async def test_the_cookie_is_secure_unless_served_on_loopback(hermes):
    add_user(hermes)
    answer = await sign_in(hermes, password="correct horse")  # served as https://hermes
    assert "secure" in answer.headers["set-cookie"].lower()
    local = httpx.AsyncClient(transport=httpx.ASGITransport(app=hermes.app),
                              base_url="http://127.0.0.1:8000")  # fmt: skip
    async with local:
        answer = await local.post(SESSION, json={"name": "ann", "password": "correct horse"})
    assert "secure" not in answer.headers["set-cookie"].lower()
    hermes.app.state.settings.cookie_secure = True  # forced, as HERMES_COOKIE_SECURE=true does
    async with httpx.AsyncClient(transport=httpx.ASGITransport(app=hermes.app),
                                 base_url="http://127.0.0.1:8000") as local:  # fmt: skip
        answer = await local.post(SESSION, json={"name": "ann", "password": "correct horse"})
    assert "secure" in answer.headers["set-cookie"].lower()


async def test_the_sweep_purges_expired_sessions(hermes):
    add_user(hermes)
    assert (await sign_in(hermes, password="correct horse")).status_code == 200
    hermes.clock.advance(hermes.app.state.settings.session_ttl_s + 1)
    await hermes.sweep()
    with hermes.db() as session:
        assert session.scalars(select(StaffSession)).all() == []


def test_a_new_sqlite_file_is_owner_only(tmp_path):
    path = tmp_path / "new.db"
    upgrade(f"sqlite:///{path}")
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
