"""What a request may cost before a route sees it (issue 15, findings 4 and 6): credentials
before the body, the body bounded while it is read, headers and URL bounded, stalls cut off."""

from __future__ import annotations

import asyncio

import httpx
import pytest

from server.app import create_app
from server.settings import Settings

MB = b"x" * (1024 * 1024)


class CountedBody:
    """A streamed request body of `chunks` megabytes that counts how many the server pulled."""

    def __init__(self, chunks: int) -> None:
        self.chunks, self.pulled = chunks, 0

    async def __aiter__(self):
        for _ in range(self.chunks):
            self.pulled += 1
            yield MB


def assert_error(response, status: int, code: str) -> None:
    assert response.status_code == status, response.text
    assert response.json()["error"]["code"] == code


async def test_a_large_body_without_credentials_is_refused_before_it_is_read(hermes):
    robot = hermes.add_robot("r1")
    body = CountedBody(50)
    response = await hermes.client.post(robot.path("state"), content=body)
    assert_error(response, 401, "unauthenticated")
    assert response.headers["www-authenticate"] == "Bearer"
    assert body.pulled == 0


async def test_a_large_streamed_body_is_refused_once_past_the_limit(hermes):
    body = CountedBody(50)
    response = await hermes.client.post("/api/v1/deliveries", content=body, headers=hermes.staff)
    assert_error(response, 413, "body_too_large")
    assert body.pulled == 1  # the first megabyte is past the limit: nothing more is read


async def test_an_announced_large_body_is_refused_before_it_is_read(hermes):
    body = CountedBody(2)
    headers = {**hermes.staff, "content-length": str(2 * len(MB))}
    response = await hermes.client.post("/api/v1/deliveries", content=body, headers=headers)
    assert_error(response, 413, "body_too_large")
    assert body.pulled == 0


async def test_a_body_within_the_limit_is_served(hermes):
    delivery = await hermes.submit(note="n" * 2000)
    assert delivery["status"] == "queued"


async def test_a_huge_header_is_refused(hermes):
    headers = {"Authorization": "Bearer " + "a" * 5_000_000}
    response = await hermes.client.get("/api/v1/deliveries", headers=headers)
    assert_error(response, 431, "headers_too_large")


async def test_a_huge_url_is_refused_with_the_error_body(hermes):
    response = await hermes.client.get("/api/v1/deliveries?x=" + "a" * 20_000,
                                       headers=hermes.staff)  # fmt: skip
    assert_error(response, 414, "uri_too_long")


@pytest.mark.parametrize("db_url", ["sqlite"], indirect=True)
async def test_a_stalled_body_is_cut_off(db_url):
    app = create_app(Settings(database_url=db_url, background_sweep=False, read_timeout_s=0.2))
    never = asyncio.Event()

    async def stalled():
        yield b'{"sender": '
        await never.wait()

    async with asyncio.timeout(30), app.router.lifespan_context(app):
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://hermes") as client:
            response = await client.post("/api/v1/deliveries", content=stalled(),
                                         headers={"Authorization": "Bearer hk_x"})  # fmt: skip
    assert_error(response, 408, "request_timeout")
