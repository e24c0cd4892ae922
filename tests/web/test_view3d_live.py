"""The 3D view beside a real dispatch server: in Chromium, a dropped stream, a closed tunnel."""

from __future__ import annotations

import math
import os
import shutil
from pathlib import Path

import httpx
import pytest
from playwright.sync_api import sync_playwright

from tests.web.view3d_support import serve_campus
from web.view3d import start_view
from web.view3d.scene import CLOSED_FLOOR, OPEN_FLOOR

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--no-first-run", "--disable-sync"]


@pytest.fixture
def campus(tmp_path):
    with serve_campus(tmp_path) as running:
        yield running


@pytest.fixture
def view(campus):
    handle = start_view(campus.live.url, campus.key, port=0, light=True, map_poll_s=0.2)
    yield handle
    handle.stop()


@pytest.fixture
def page():
    executable = shutil.which("chromium")
    assert executable, "Debian's chromium is needed: apt-get install -y chromium"
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=executable, args=CHROMIUM_ARGS)
        yield browser.new_page(viewport={"width": 1280, "height": 800})
        browser.close()


def screenshot_path(tmp_path: Path) -> Path:
    """Where the screenshot goes: $HERMES_SCREENSHOTS if set (to look at), else the test's tmp."""
    folder = Path(os.environ.get("HERMES_SCREENSHOTS", tmp_path))
    folder.mkdir(parents=True, exist_ok=True)
    return folder / "view3d.png"


def report_state(campus, pose: dict, layer: str = "wall_following") -> None:
    """The robot's own state report, over HTTP with its token."""
    body = {"layer": layer, "battery": 0.64, "docked": False, "last_beacon": "Southam",
            "pose": pose}
    answer = httpx.post(f"{campus.live.url}/api/v1/robots/{campus.robot_id}/state", json=body,
                        headers=campus.robot_headers, timeout=10)
    assert answer.status_code == 200, answer.text


def submit_delivery(campus) -> int:
    """A delivery from Loeb to Nicol, submitted with the staff key; its id."""
    body = {"sender": "Mail room", "recipient": "Dr. Ada", "pickup": "Loeb",
            "destination": "Nicol"}
    answer = httpx.post(f"{campus.live.url}/api/v1/deliveries", json=body, timeout=10,
                        headers={"Authorization": f"Bearer {campus.key}"})
    assert answer.status_code == 201, answer.text
    return answer.json()["id"]


def test_the_view_shows_the_campus_and_the_fleet_and_follows_a_robot(campus, view, page,
                                                                       tmp_path):
    view.feed.wait_for(lambda s: s.connected and campus.robot_id in s.robots, timeout_s=10)
    page.goto(view.url)
    page.locator("canvas").first.wait_for(timeout=15_000)
    page.get_by_text("● Live", exact=True).wait_for(timeout=15_000)
    page.get_by_role("cell", name="atlas", exact=True).wait_for(timeout=15_000)

    report_state(campus, {"x": 0.0, "y": 60.0, "yaw": math.pi / 2})
    state = view.feed.wait_for(lambda s: s.robots[campus.robot_id].pose is not None, 10)
    assert state.robots[campus.robot_id].pose == (0.0, 60.0, math.pi / 2)
    marker = view.robots.markers[campus.robot_id]
    assert tuple(marker.frame.position) == (0.0, 60.0, 0.0) and marker.frame.visible
    assert marker.label.text == "atlas · idle 64%"
    page.get_by_role("cell", name="wall_following", exact=True).wait_for(timeout=10_000)

    delivery = submit_delivery(campus)  # the idle robot gets it at once (queued, then assigned)
    state = view.feed.wait_for(
        lambda s: delivery in s.deliveries and s.deliveries[delivery].status != "queued", 10)
    assert (state.deliveries[delivery].status, state.deliveries[delivery].robot_id) == (
        "assigned", campus.robot_id)
    row = page.get_by_role("row").filter(has_text="Nicol")
    row.get_by_role("cell", name="assigned", exact=True).wait_for(timeout=10_000)
    row.get_by_role("cell", name="atlas", exact=True).wait_for(timeout=10_000)
    state = view.feed.wait_for(lambda s: campus.robot_id in s.routes, 10)
    assert state.routes[campus.robot_id][-1] == "LoebDock"  # first the pickup leg, at Loeb
    assert campus.robot_id in view.routes.lines
    page.screenshot(path=screenshot_path(tmp_path))


def test_the_view_says_disconnected_and_reconnects_when_the_server_returns(campus, view,
                                                                           tmp_path):
    view.feed.wait_for(lambda s: s.connected, timeout_s=10)
    campus.live.stop()
    down = view.feed.wait_for(lambda s: not s.connected, timeout_s=10)
    assert "retrying in" in down.problem
    assert view.panel.status.content.startswith("**○ Disconnected**")
    assert view.state.robots[campus.robot_id].name == "atlas"  # the last fleet stays shown
    campus.live = campus.restart()
    report_state(campus, {"x": 340.0, "y": 150.0, "yaw": 0.0}, layer="docking")
    state = view.feed.wait_for(
        lambda s: s.connected and s.robots[campus.robot_id].layer == "docking", timeout_s=15)
    assert state.robots[campus.robot_id].pose == (340.0, 150.0, 0.0)
    assert view.panel.status.content.startswith("**● Live**")


def test_a_tunnel_closed_by_an_admin_turns_red_in_the_view(campus, view):
    view.feed.wait_for(lambda s: s.connected, timeout_s=10)
    headers = {"Authorization": f"Bearer {campus.key}"}
    tunnels = httpx.get(f"{campus.live.url}/api/v1/map", headers=headers).json()["tunnels"]
    tunnel = next(t for t in tunnels if (t["a"], t["b"]) == ("Loeb", "Southam"))
    path = f"{campus.live.url}/api/v1/map/tunnels/{tunnel['id']}"
    assert httpx.post(f"{path}/close", headers=headers).status_code == 200
    view.feed.wait_for(lambda s: "Loeb-Southam" in s.closed_tunnels, timeout_s=10)
    assert tuple(view.campus.tunnels["Loeb-Southam"].floor.color) == CLOSED_FLOOR
    assert httpx.post(f"{path}/open", headers=headers).status_code == 200
    view.feed.wait_for(lambda s: not s.closed_tunnels, timeout_s=10)
    assert tuple(view.campus.tunnels["Loeb-Southam"].floor.color) == OPEN_FLOOR


def test_the_view_stops_cleanly_even_at_once(campus):
    handle = start_view(campus.live.url, campus.key, port=0, light=True)
    port = handle.port
    handle.stop()
    assert not handle.feed.alive
    with pytest.raises(httpx.ConnectError):
        httpx.get(f"http://127.0.0.1:{port}/", timeout=2)
