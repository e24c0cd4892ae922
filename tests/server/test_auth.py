"""Robot tokens work only on their own robot's paths; staff calls need a session or an API key."""

from __future__ import annotations

from sqlalchemy import select

from server.models import ApiKey, Robot, User
from server.services import staff
from tests.server.test_bad_input import assert_error


async def test_robot_call_without_a_token_is_401(hermes):
    robot = hermes.add_robot("r1")
    response = await hermes.client.post(robot.path("request_trip"), json={})
    assert_error(response, 401, "unauthenticated")


async def test_a_token_for_another_robot_is_403(hermes):
    one, two = hermes.add_robot("r1"), hermes.add_robot("r2")
    response = await hermes.client.post(
        two.path("beacon"), json={"beacon": "I1"}, headers=one.headers
    )
    assert_error(response, 403, "forbidden")
    with hermes.db() as session:
        assert session.get(Robot, two.id).last_beacon == "B1"  # nothing was recorded


async def test_a_made_up_token_is_403(hermes):
    robot = hermes.add_robot("r1")
    body = {"layer": "idle", "battery": 1.0, "docked": True}
    guess = {"Authorization": "Bearer hr_guess"}
    assert_error(
        await hermes.client.post(robot.path("state"), json=body, headers=guess), 403, "forbidden"
    )
    with hermes.db() as session:
        assert session.get(Robot, robot.id).online is False  # a refused call is no sign of life


async def test_without_a_token_even_a_bad_body_is_401(hermes):
    robot = hermes.add_robot("r1")
    assert_error(await hermes.client.post(robot.path("state"), json={}), 401, "unauthenticated")


async def test_staff_calls_need_credentials(hermes):
    assert_error(await hermes.client.get("/api/v1/deliveries"), 401, "unauthenticated")
    assert_error(
        await hermes.client.get("/api/v1/map", headers={"Authorization": "Bearer hk_nope"}), 401
    )
    robot = hermes.add_robot("r1")
    assert_error(await hermes.client.get("/api/v1/robots", headers=robot.headers), 401)


async def test_secrets_are_stored_only_as_hashes(hermes):
    robot = hermes.add_robot("r1")
    with hermes.db() as session:
        user, password = staff.create_user(
            session=session, name="ann", password=None, admin=False, now=hermes.clock()
        )
        row = session.scalars(select(Robot).where(Robot.id == robot.id)).one()
        assert robot.token not in row.token_hash and row.token_hash == staff.hash_token(robot.token)
        assert password not in session.get(User, user.id).password_hash
        assert session.get(User, user.id).password_hash.startswith("$argon2")
        keys = session.scalars(select(ApiKey.key_hash)).all()
        assert hermes.staff["Authorization"].split()[1] not in keys


async def test_sign_in_sets_a_session_cookie_that_works_and_signs_out(hermes):
    with hermes.db() as session:
        staff.create_user(
            session=session, name="ann", password="correct horse", admin=False, now=hermes.clock()
        )
    bad = await hermes.client.post("/api/v1/session", json={"name": "ann", "password": "wrong"})
    assert_error(bad, 401, "unauthenticated", "password")
    good = await hermes.client.post(
        "/api/v1/session", json={"name": "ann", "password": "correct horse"}
    )
    assert good.status_code == 200 and good.json()["name"] == "ann"
    assert (await hermes.client.get("/api/v1/deliveries")).status_code == 200
    assert (await hermes.client.delete("/api/v1/session")).status_code == 204
    hermes.client.cookies.clear()
    assert (await hermes.client.get("/api/v1/deliveries")).status_code == 401


async def test_sessions_expire(hermes):
    with hermes.db() as session:
        staff.create_user(
            session=session, name="ann", password="pw", admin=False, now=hermes.clock()
        )
    await hermes.client.post("/api/v1/session", json={"name": "ann", "password": "pw"})
    hermes.clock.advance(9 * 3600)
    assert_error(await hermes.client.get("/api/v1/deliveries"), 401)


async def test_creating_robots_needs_an_admin(hermes):
    with hermes.db() as session:
        _row, key = staff.create_api_key(
            session=session, name="tool", admin=False, now=hermes.clock()
        )
    plain = {"Authorization": f"Bearer {key}"}
    response = await hermes.client.post("/api/v1/robots", json={"name": "r9"}, headers=plain)
    assert_error(response, 403, "forbidden")
    created = await hermes.staff_post("/api/v1/robots", {"name": "r9", "home": "B3"})
    assert created.status_code == 201
    body = created.json()
    assert body["token"].startswith("hr_") and body["last_beacon"] == "B3"
    again = await hermes.client.get(f"/api/v1/robots/{body['id']}", headers=hermes.staff)
    assert "token" not in again.json()
    assert_error(
        await hermes.staff_post("/api/v1/robots", {"name": "r9"}), 409, "duplicate", "name"
    )
    assert_error(
        await hermes.staff_post("/api/v1/robots", {"name": "r8", "home": "Z"}),
        422,
        "unknown_beacon",
        "home",
    )
