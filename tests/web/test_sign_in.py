"""Signing in and out of the pages, and the CSRF token every form carries."""

from __future__ import annotations

from server.deps import SESSION_COOKIE


async def test_a_page_without_a_session_sends_the_browser_to_sign_in(pages):
    answer = await pages.client.get("/deliveries?status=queued")
    assert answer.status_code == 303
    assert answer.headers["location"] == "/signin?next=/deliveries%3Fstatus%3Dqueued"


async def test_signing_in_sets_the_session_and_goes_where_the_user_was_going(pages):
    answer = await pages.sign_in()
    assert answer.status_code == 303 and answer.headers["location"] == "/deliveries"
    assert pages.client.cookies.get(SESSION_COOKIE)
    listing = await pages.client.get("/deliveries")
    assert listing.status_code == 200 and "ada" in listing.text and "Sign out" in listing.text
    # the API sees the same session
    assert (await pages.client.get("/api/v1/session")).json()["name"] == "ada"


async def test_a_wrong_password_is_refused_beside_the_field(pages):
    answer = await pages.sign_in(password="wrong")
    assert answer.status_code == 401
    assert 'id="password-error"' in answer.text and "Wrong name or password." in answer.text
    assert not pages.client.cookies.get(SESSION_COOKIE)


async def test_an_empty_name_is_refused_beside_the_name(pages):
    answer = await pages.sign_in(name="")
    assert answer.status_code == 422
    assert 'id="name-error"><bdi>Required.</bdi>' in answer.text


async def test_a_form_without_its_token_is_refused_and_changes_nothing(pages):
    form = {"name": "ada", "password": "correct horse battery"}
    answer = await pages.client.post("/signin", data=form)
    assert answer.status_code == 403 and "Form expired" in answer.text
    assert not pages.client.cookies.get(SESSION_COOKIE)
    await pages.sign_in()
    stolen = {"csrf_token": "0" * 64, "sender": "a", "recipient": "b", "pickup": "Building 1",
              "destination": "Building 2", "priority": "normal"}
    assert (await pages.client.post("/deliveries/new", data=stolen)).status_code == 403
    assert await pages.deliveries() == []


async def test_the_token_before_signing_in_does_not_pass_after(pages):
    before = await pages.token()
    await pages.sign_in()
    form = {"csrf_token": before, "sender": "a", "recipient": "b", "pickup": "Building 1",
            "destination": "Building 2", "priority": "normal"}
    assert (await pages.client.post("/deliveries/new", data=form)).status_code == 403


async def test_signing_out_ends_the_session(pages):
    await pages.sign_in()
    answer = await pages.post_form("/signout", {}, page="/deliveries")
    assert answer.status_code == 303 and answer.headers["location"] == "/signin"
    assert (await pages.client.get("/deliveries")).status_code == 303
    assert (await pages.client.get("/api/v1/session")).status_code == 401


async def test_next_never_leaves_the_site(pages):
    token = await pages.token()
    form = {"csrf_token": token, "name": "ada", "password": "correct horse battery",
            "next": "//evil.example/"}
    answer = await pages.client.post("/signin", data=form)
    assert answer.headers["location"] == "/deliveries"


async def test_pages_forbid_outside_scripts_and_framing(pages):
    answer = await pages.client.get("/signin")
    policy = answer.headers["content-security-policy"]
    assert "script-src 'self'" in policy and "frame-ancestors 'none'" in policy
