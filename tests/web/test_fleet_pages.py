"""The fleet, a robot's page with its mind and events, and the map with its tunnels."""

from __future__ import annotations

import re

from server.protocol import StateReport

MIND = {"layer": "navigating", "intentions": ["+!deliver(B4)", "+!follow_wall(right)"],
        "beliefs": ["navigationInstruction(l_turn)", "battery(0.8)"]}


def state(**changes) -> dict:
    return {"layer": "wall_following", "battery": 0.8, "docked": False, "last_beacon": "I1",
            **changes}


async def test_the_fleet_lists_each_robot_with_its_state(pages):
    await pages.sign_in()
    r1, _r2 = pages.robot("r1", home="B1"), pages.robot("r2", home="B3")
    await pages.robot_call(r1, "state", state(battery=0.42))
    fleet = (await pages.client.get("/fleet")).text
    row = re.search(r'<tr data-robot-id="1">(.*?)</tr>', fleet, re.S).group(1)
    assert "state-idle" in row and "wall_following" in row and "42 %" in row and "I1" in row
    other = re.search(r'<tr data-robot-id="2">(.*?)</tr>', fleet, re.S).group(1)
    assert "state-offline" in other and "never" in other and "<bdi>B3</bdi> (docked)" in other


async def test_a_robots_page_shows_its_mind_and_its_recent_events(pages):
    await pages.sign_in()
    robot = pages.robot("r1", home="B1")
    await pages.robot_call(robot, "state", state(mind=MIND))
    await pages.robot_call(robot, "events", {"type": "bumped", "node": "I1", "detail": "left"})
    page = (await pages.client.get(f"/fleet/{robot.id}")).text
    assert "<code><bdi>+!deliver(B4)</bdi></code>" in page
    assert "navigationInstruction(l_turn)" in page and "<dd><bdi>navigating</bdi></dd>" in page
    events = page[page.index("Recent events"):]
    assert events.index("robot bumped") < events.index("state")  # newest first
    assert "detail: <bdi>left</bdi>" in events and "docked: <bdi>no</bdi>" in events


async def test_a_robot_without_a_mind_report_says_so(pages):
    await pages.sign_in()
    robot = pages.robot("r1", home="B1")
    await pages.robot_call(robot, "state", state())
    page = (await pages.client.get(f"/fleet/{robot.id}")).text
    assert "has not reported its mind" in page


async def test_a_mind_too_large_is_refused_by_the_protocol(pages):
    robot = pages.robot("r1", home="B1")
    answer = await pages.client.post(
        f"/api/v1/robots/{robot.id}/state", headers=robot.headers,
        json=state(mind={"intentions": ["x"] * 13}),
    )
    assert answer.status_code == 422 and answer.json()["error"]["field"] == "mind.intentions"
    assert "mind" in StateReport.model_json_schema()["properties"]


async def test_the_map_draws_buildings_beacons_robots_and_closed_tunnels(pages):
    await pages.sign_in()
    pages.robot("r1", home="B1")
    tunnels = (await pages.client.get("/api/v1/map", headers=pages.api)).json()["tunnels"]
    await pages.client.post(f"/api/v1/map/tunnels/{tunnels[0]['id']}/close", headers=pages.api)
    page = (await pages.client.get("/map")).text
    for label in ("Building 1", "Building 5", ">I1<", ">I2<"):
        assert label in page
    assert page.count('class="tunnel closed"') == 1 and "✕ closed" in page
    # B1 is at (10, 0); the maze spans x -10..10, y -10..20: a unit of 30/45 m, a margin of 5
    margin = 5 * 30 / 45
    x, y = round(10 + 10 + margin, 2), round(20 - 0 + margin, 2)
    assert 'id="robot-1"' in page and f'transform="translate({x},{y})"' in page


async def test_an_admin_closes_and_reopens_a_tunnel_from_the_map(pages):
    await pages.sign_in()
    tunnel = (await pages.client.get("/api/v1/map", headers=pages.api)).json()["tunnels"][1]
    path = f"/map/tunnels/{tunnel['id']}"
    closed = await pages.post_form(f"{path}/close", {}, page="/map")
    assert closed.status_code == 303
    shown = (await pages.client.get(closed.headers["location"])).text
    assert "Tunnel I1 – B1 closed: no route is planned through it." in shown
    assert not (await pages.client.get("/api/v1/map")).json()["tunnels"][1]["open"]
    assert "Reopen tunnel I1 – B1" in (await pages.client.get("/map")).text
    await pages.post_form(f"{path}/open", {}, page="/map")
    assert (await pages.client.get("/api/v1/map")).json()["tunnels"][1]["open"]


async def test_staff_who_are_not_admins_cannot_close_a_tunnel(pages):
    await pages.sign_in("bob")
    page = (await pages.client.get("/map")).text
    assert "Close tunnel" not in page
    answer = await pages.post_form("/map/tunnels/1/close", {}, page="/map")
    assert answer.status_code == 403
    assert all(t["open"] for t in (await pages.client.get("/api/v1/map")).json()["tunnels"])
