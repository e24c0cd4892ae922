"""`/docs` works on a machine without internet (issue 15, finding 10): Swagger UI's assets come
from the server itself, and the page lists the operations (Debian's Chromium, every request
to another host refused)."""

from __future__ import annotations

import asyncio
import shutil

import pytest
from sse_starlette.sse import AppStatus

from server.app import create_app
from tests.server.test_stream import LiveServer

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking"]


def operations_listed(url: str) -> tuple[int, list[str]]:
    """How many operations the docs page lists, and the requests it tried to send elsewhere."""
    from playwright.sync_api import sync_playwright

    executable = shutil.which("chromium")
    assert executable, "Chromium is missing: apt-get install -y chromium"
    elsewhere: list[str] = []

    def only_the_server(route):
        if route.request.url.startswith(url):
            return route.continue_()
        elsewhere.append(route.request.url)
        return route.abort()

    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)
        try:
            page = browser.new_page()
            page.route("**/*", only_the_server)
            page.goto(f"{url}/docs")
            page.wait_for_selector(".opblock", timeout=15_000)
            return page.locator(".opblock").count(), elsewhere
        finally:
            browser.close()


@pytest.mark.parametrize("db_url", ["sqlite"], indirect=True)
async def test_the_docs_page_lists_the_operations_without_a_network(settings, clock):
    app = create_app(settings, clock=clock)
    server = LiveServer(app)
    await server.start()
    try:
        listed, elsewhere = await asyncio.to_thread(operations_listed, server.url)
    finally:
        server.stop()
        server.thread.join(15)
        AppStatus.should_exit = False  # sse-starlette's flag is process-wide
    operations = sum(len(ops) for ops in app.openapi()["paths"].values())
    assert elsewhere == []
    assert listed == operations
