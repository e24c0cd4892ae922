"""The pages in a real browser (Debian's Chromium driven by Playwright) against a real server:
sign in, submit a delivery, find it, watch a robot move on the live map, confirm "loaded";
a form with bad input shows its errors and creates nothing.

Screenshots go to $HERMES_SCREENSHOTS when it is set (to look at), else to the test's tmp dir.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import httpx
import pytest

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--no-first-run", "--disable-sync"]
WAIT_MS = 15_000  # the longest a page may take to show what the test waits for


@pytest.fixture(scope="module")
def browser():
    """Debian's Chromium (`apt-get install chromium`; `.ci/run` installs it when missing)."""
    from playwright.sync_api import sync_playwright

    executable = shutil.which("chromium")
    assert executable, "Chromium is missing: apt-get install -y chromium"
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture
def shots(tmp_path) -> Path:
    folder = Path(os.environ.get("HERMES_SCREENSHOTS") or tmp_path)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


@pytest.fixture
def page(browser, live_server):
    """A fresh browser tab (its own cookies) on the live server, closed before the server."""
    context = browser.new_context(base_url=live_server.url, viewport={"width": 1280, "height": 860})
    context.set_default_timeout(WAIT_MS)
    tab = context.new_page()
    errors: list[str] = []
    tab.on("pageerror", lambda exc: errors.append(str(exc)))
    yield tab
    context.close()
    assert errors == [], f"the pages' scripts failed: {errors}"


def robot_call(server, robot, call: str, body: dict) -> dict:
    answer = httpx.post(f"{server.url}/api/v1/robots/{robot.id}/{call}", json=body,
                        headers=robot.headers, timeout=10)
    assert answer.status_code == 200, answer.text
    return answer.json()


def api_deliveries(server) -> list[dict]:
    answer = httpx.get(f"{server.url}/api/v1/deliveries", timeout=10,
                       headers={"Authorization": f"Bearer {server.key}"})
    return answer.json()


def sign_in(page, server, name: str = "ada") -> None:
    page.goto("/deliveries")
    assert "/signin" in page.url
    page.get_by_label("User name").fill(name)
    page.get_by_label("Password").fill(server.password)
    page.get_by_role("button", name="Sign in").click()
    page.wait_for_url("**/deliveries")


def test_a_delivery_from_the_form_to_loaded_while_the_map_follows_its_robot(
    page, live_server, shots
):
    robot = live_server.robot("r1", home="B1")
    robot_call(live_server, robot, "state",
               {"layer": "idle", "battery": 0.9, "docked": True, "last_beacon": "B1"})
    sign_in(page, live_server)
    page.screenshot(path=shots / "deliveries-empty.png", full_page=True)

    page.get_by_role("link", name="New delivery").first.click()
    page.get_by_label("Sender").fill("Mail room")
    page.get_by_label("Recipient").fill("Dr. Ada Lovelace")
    page.get_by_label("Pickup building").select_option("Building 2")
    page.get_by_label("Destination building").select_option("Building 4")
    page.get_by_label("Urgent").check()
    page.get_by_label("Note (optional)").fill("Signed copies: keep flat")
    page.screenshot(path=shots / "new-delivery.png", full_page=True)
    page.get_by_role("button", name="Submit delivery").click()
    page.wait_for_url("**/deliveries/*?done=submitted")
    delivery_id = int(page.url.split("/")[-1].split("?")[0])
    assert page.get_by_role("heading", name=f"Delivery #{delivery_id}").is_visible()
    page.screenshot(path=shots / "tracking-assigned.png", full_page=True)

    page.goto("/deliveries")
    page.get_by_label("Search").fill("lovelace")
    page.get_by_role("button", name="Filter").click()
    assert page.get_by_role("link", name=f"#{delivery_id}").is_visible()
    page.locator("body[data-live=on]").wait_for()
    robot_call(live_server, robot, "request_trip", {})
    robot_call(live_server, robot, "beacon", {"beacon": "I1"})  # on its way to the pickup
    row = page.locator(f'tr[data-delivery-id="{delivery_id}"] [data-field="status"]')
    page.locator(f'tr[data-delivery-id="{delivery_id}"] .status-picking_up').wait_for()
    assert row.inner_text() == "picking up"
    other = {"sender": "Registrar", "recipient": "Bursary", "pickup": "Building 3",
             "destination": "Building 5"}
    answer = httpx.post(f"{live_server.url}/api/v1/deliveries", json=other, timeout=10,
                        headers={"Authorization": f"Bearer {live_server.key}"})
    assert answer.status_code == 201, answer.text
    page.get_by_text("1 more changed or new").wait_for()  # not in this search's list
    page.screenshot(path=shots / "deliveries-search.png", full_page=True)

    page.goto("/map")
    page.get_by_text("Live: following the fleet").wait_for()
    marker = page.locator("#robot-1")
    at_i1 = marker.get_attribute("transform")
    robot_call(live_server, robot, "beacon", {"beacon": "B2"})
    page.locator('#robot-1[data-beacon="B2"]').wait_for()
    margin = 5 * 30 / 45  # the maze spans x -10..10, y -10..20; B2 is at (0, -10)
    at_b2 = f"translate({0 + 10 + margin:.2f},{20 + 10 + margin:.2f})"
    assert marker.get_attribute("transform") == at_b2 != at_i1
    marker.focus()
    page.keyboard.press("Enter")  # the markers answer the keyboard as buttons do
    detail = page.locator("#robot-detail")
    assert "Route ahead\nB2" in detail.inner_text()  # the leg's route from where it is
    robot_call(live_server, robot, "state", {"layer": "docking", "battery": 0.9, "docked": False,
                                             "last_beacon": "B2",
                                             "pose": {"x": 0.0, "y": -9.0, "yaw": -1.5708}})
    heading = marker.locator(".heading")
    page.locator('#robot-1 .heading[transform="rotate(90.0)"]').wait_for()  # facing south
    assert heading.get_attribute("hidden") is None
    assert page.locator("#route-line").get_attribute("points") != ""
    page.screenshot(path=shots / "live-map.png", full_page=True)

    page.goto(f"/deliveries/{delivery_id}")  # open while the robot docks: the page follows
    page.locator("body[data-live=on]").wait_for()
    assert page.locator("#delivery-status").inner_text() == "picking up"
    robot_call(live_server, robot, "events", {"type": "docked", "node": "B2", "detail": ""})
    page.get_by_role("button", name="Confirm loaded (mail is aboard)").click()
    page.get_by_text("Marked loaded").wait_for()
    assert page.locator("#delivery-status").inner_text() == "delivering"
    page.screenshot(path=shots / "tracking-loaded.png", full_page=True)
    assert [d["status"] for d in api_deliveries(live_server)] == ["queued", "delivering"]

    mind = {"layer": "navigating", "intentions": ["+!deliver(B4)", "+!follow_wall(right)"],
            "beliefs": ["navigationInstruction(forward)", "leg(delivery, B4)", "battery(0.9)"]}
    robot_call(live_server, robot, "state", {"layer": "wall_following", "battery": 0.88,
                                             "docked": False, "last_beacon": "I1", "mind": mind})
    page.goto("/fleet/1")
    assert page.get_by_text("+!deliver(B4)").is_visible()
    page.locator("body[data-live=on]").wait_for()
    docking = {**mind, "layer": "docking", "intentions": ["+!dock(B4)", "+!deliver(B4)"]}
    robot_call(live_server, robot, "state", {"layer": "docking", "battery": 0.87,
                                             "docked": False, "last_beacon": "I2",
                                             "mind": docking})
    page.get_by_text("+!dock(B4)").wait_for()  # the mind as its latest report has it
    page.screenshot(path=shots / "robot-page.png", full_page=True)
    page.goto("/fleet")
    page.locator("body[data-live=on]").wait_for()
    robot_call(live_server, robot, "state", {"layer": "docking", "battery": 0.5,
                                             "docked": False, "last_beacon": "I2"})
    page.locator('tr[data-robot-id="1"] [data-field="battery"]', has_text="50 %").wait_for()
    assert page.locator('tr[data-robot-id="1"] [data-field="layer"]').inner_text() == "docking"
    page.screenshot(path=shots / "fleet.png", full_page=True)


def test_a_form_with_bad_input_shows_its_errors_and_creates_nothing(page, live_server, shots):
    sign_in(page, live_server)
    page.goto("/deliveries/new")
    page.get_by_label("Recipient").fill("Prof. Hopper")
    page.get_by_label("Pickup building").select_option("Building 3")
    page.get_by_label("Destination building").select_option("Building 3")
    page.get_by_role("button", name="Submit delivery").click()
    sender_error = page.locator("#sender-error")
    assert sender_error.inner_text() == "⚠ Required." or sender_error.inner_text() == "Required."
    assert page.get_by_label("Sender").get_attribute("aria-invalid") == "true"
    assert page.get_by_label("Recipient").input_value() == "Prof. Hopper"
    page.screenshot(path=shots / "new-delivery-errors.png", full_page=True)

    page.get_by_label("Sender").fill("Mail room")
    page.get_by_role("button", name="Submit delivery").click()
    destination_error = page.locator("#destination-error")
    assert "same building" in destination_error.inner_text()
    assert api_deliveries(live_server) == []


def test_the_pages_fit_a_phone(browser, live_server, shots):
    context = browser.new_context(base_url=live_server.url, viewport={"width": 390, "height": 844},
                                  is_mobile=True)
    tab = context.new_page()
    try:
        sign_in(tab, live_server)
        for path, name in (("/deliveries/new", "phone-new-delivery"), ("/map", "phone-map")):
            tab.goto(path)
            width = tab.evaluate("document.documentElement.scrollWidth")
            assert width <= 390, f"{path} is {width} px wide on a 390 px phone"
            tab.screenshot(path=shots / f"{name}.png", full_page=True)
    finally:
        context.close()


def test_the_pages_work_without_javascript(browser, live_server, shots):
    context = browser.new_context(base_url=live_server.url, java_script_enabled=False)
    tab = context.new_page()
    try:
        sign_in(tab, live_server)
        tab.goto("/deliveries/new")
        tab.get_by_label("Sender").fill("Mail room")
        tab.get_by_label("Recipient").fill("Registrar")
        tab.get_by_label("Pickup building").select_option("Building 1")
        tab.get_by_label("Destination building").select_option("Building 5")
        tab.get_by_role("button", name="Submit delivery").click()
        tab.wait_for_url("**/deliveries/*?done=submitted")
        tab.get_by_role("button", name="Cancel delivery").click()
        tab.get_by_text("Cancelled.").wait_for()
        tab.goto("/map")
        assert tab.get_by_text("Live updates need JavaScript").is_visible()
        tab.screenshot(path=shots / "map-without-javascript.png", full_page=True)
    finally:
        context.close()
    assert [d["status"] for d in api_deliveries(live_server)] == ["cancelled"]


def test_an_admin_closes_a_tunnel_picked_on_the_map(page, live_server, shots):
    sign_in(page, live_server)
    page.goto("/map")
    # I1 – B1 on the drawing: a straight line's box has no height, which Playwright counts as
    # hidden, so the click goes to the middle of the line without that check
    page.locator("#tunnel-line-2").click(force=True)
    close = page.get_by_role("button", name="Close tunnel I1 – B1")
    assert close.is_visible()  # its entry, opened and shown by the map's script
    close.click()
    page.get_by_text("Tunnel I1 – B1 closed").wait_for()
    assert "closed" in page.locator("#tunnel-line-2").get_attribute("class")
    assert page.get_by_role("button", name="Reopen tunnel I1 – B1").first.is_visible()
    page.screenshot(path=shots / "map-tunnel-closed.png", full_page=True)
