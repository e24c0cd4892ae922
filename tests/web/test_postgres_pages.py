"""The pages on PostgreSQL: a delivery from the form to loaded, and a robot's page."""

from __future__ import annotations

import pytest

pytestmark = pytest.mark.postgres


async def test_the_pages_on_postgresql(pg_pages):
    pages = pg_pages
    await pages.sign_in()
    robot = pages.robot("r1", home="B2")  # docked at the pickup: the mail can be loaded at once
    mind = {"layer": "docked", "intentions": ["+!wait_for_load"], "beliefs": ["docked(B2)"]}
    await pages.robot_call(robot, "state", {"layer": "idle", "battery": 0.9, "docked": True,
                                            "last_beacon": "B2", "mind": mind})
    form = {"sender": "Mail room", "recipient": "Dr. Ada", "pickup": "Building 2",
            "destination": "Building 4", "priority": "urgent", "note": ""}
    location = (await pages.post_form("/deliveries/new", form)).headers["location"]
    assert (await pages.deliveries())[0]["status"] == "awaiting_load"
    path = location.split("?")[0]
    assert "Confirm loaded" in (await pages.client.get(path)).text
    loaded = await pages.post_form(f"{path}/loaded", {}, page=path)
    assert loaded.headers["location"].endswith("?done=loaded")
    assert (await pages.deliveries())[0]["status"] == "delivering"
    robot_page = (await pages.client.get(f"/fleet/{robot.id}")).text
    assert "+!wait_for_load" in robot_page and "delivery leg to <bdi>B4</bdi>" in robot_page
    assert 'data-delivery-id="1"' in (await pages.client.get("/deliveries?q=ada")).text
