"""The new-delivery form, the list with its filters, and the tracking page's actions."""

from __future__ import annotations

import re

GOOD = {"sender": "Mail room", "recipient": "Dr. Ada", "pickup": "Building 2",
        "destination": "Building 4", "priority": "normal", "note": ""}


def error_of(page: str, field: str) -> str | None:
    """The error shown beside one field of a page, if any."""
    found = re.search(rf'id="{field}-error">(.*?)</p>', page, re.S)
    return found.group(1).removeprefix("<bdi>").removesuffix("</bdi>") if found else None


async def submit(pages, **changes):
    return await pages.post_form("/deliveries/new", {**GOOD, **changes})


async def test_the_form_offers_the_maps_buildings_and_the_priorities(pages):
    await pages.sign_in()
    form = (await pages.client.get("/deliveries/new")).text
    for building in ("Building 1", "Building 5"):
        assert f'<option value="{building}">' in form
    assert 'value="urgent"' in form and 'value="normal" checked' in form
    for field in ("sender", "recipient", "pickup", "destination", "note"):
        assert f'<label for="{field}">' in form


async def test_a_good_form_queues_the_delivery_and_shows_its_tracking_page(pages):
    await pages.sign_in()
    answer = await submit(pages, note="fragile")
    stored = await pages.deliveries()
    assert len(stored) == 1 and stored[0]["note"] == "fragile"
    assert answer.status_code == 303
    assert answer.headers["location"] == f"/deliveries/{stored[0]['id']}?done=submitted"
    tracking = (await pages.client.get(answer.headers["location"])).text
    assert "Delivery submitted" in tracking and "queued" in tracking
    assert "Cancel delivery" in tracking and "Confirm loaded" not in tracking


async def test_missing_fields_are_shown_beside_each_and_nothing_is_created(pages):
    await pages.sign_in()
    answer = await submit(pages, sender="", recipient=" ", pickup="")
    assert answer.status_code == 422
    for field in ("sender", "recipient", "pickup"):
        assert error_of(answer.text, field) == "Required."
    assert error_of(answer.text, "destination") is None
    assert 'value="Building 4" selected' in answer.text  # what was typed is kept
    assert await pages.deliveries() == []


async def test_the_servers_own_refusals_are_shown_beside_their_field(pages):
    await pages.sign_in()
    same = await submit(pages, destination="Building 2")
    assert error_of(same.text, "destination") == "Pickup and destination are the same building."
    unknown = await submit(pages, pickup="Atlantis")
    assert error_of(unknown.text, "pickup") == "Unknown building &#39;Atlantis&#39;."
    long_note = await submit(pages, note="x" * 2001)
    assert "at most 2000 characters" in error_of(long_note.text, "note")
    assert await pages.deliveries() == []


async def test_user_text_is_escaped_and_hidden_characters_are_refused_beside_their_field(pages):
    await pages.sign_in()
    answer = await submit(pages, sender="<script>alert(1)</script>")
    tracking = (await pages.client.get(answer.headers["location"])).text
    assert "<script>alert" not in tracking
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in tracking
    refused = await submit(pages, recipient="Eve\u202eevil")
    assert refused.status_code == 422
    assert "U+202E" in error_of(refused.text, "recipient")
    assert len(await pages.deliveries()) == 1


async def test_the_list_filters_by_status_and_finds_by_search(pages):
    await pages.sign_in()
    await submit(pages, recipient="Prof. Turing")
    await submit(pages, recipient="Dr. Hopper", pickup="Building 3")
    first, second = sorted(d["id"] for d in await pages.deliveries())
    await pages.post_form(f"/deliveries/{first}/cancel", {}, page=f"/deliveries/{first}")
    found = (await pages.client.get("/deliveries", params={"q": "hopper"})).text
    assert f'data-delivery-id="{second}"' in found and f'data-delivery-id="{first}"' not in found
    cancelled = (await pages.client.get("/deliveries", params={"status": "cancelled"})).text
    assert f'data-delivery-id="{first}"' in cancelled
    assert f'data-delivery-id="{second}"' not in cancelled
    assert "1 delivery" in cancelled


async def drive_to_pickup(pages, robot):
    """The robot's calls that take it from B1 to its pickup at B2, where it docks."""
    await pages.robot_call(robot, "state", {"layer": "idle", "battery": 0.9, "docked": True,
                                            "last_beacon": "B1"})
    assert (await pages.robot_call(robot, "request_trip", {}))["instruction"] == "start"
    await pages.robot_call(robot, "beacon", {"beacon": "I1"})
    await pages.robot_call(robot, "beacon", {"beacon": "B2"})
    await pages.robot_call(robot, "events", {"type": "docked", "node": "B2", "detail": ""})


async def test_loaded_appears_when_the_robot_waits_and_moves_the_delivery_on(pages):
    await pages.sign_in()
    robot = pages.robot("r1", home="B1")
    location = (await submit(pages)).headers["location"].split("?")[0]
    await drive_to_pickup(pages, robot)
    tracking = (await pages.client.get(location)).text
    assert "Confirm loaded" in tracking and '<a href="/fleet/1"><bdi>r1</bdi></a>' in tracking
    assert re.search(r"awaiting load</span>\s*<time", tracking)  # the step has its time
    answer = await pages.post_form(f"{location}/loaded", {}, page=location)
    assert answer.headers["location"] == f"{location}?done=loaded"
    after = (await pages.client.get(answer.headers["location"])).text
    assert "Marked loaded" in after and 'id="delivery-status">delivering' in after
    assert "Confirm loaded" not in after and "Cancel delivery" not in after
    again = await pages.post_form(f"{location}/loaded", {}, page=location)
    assert again.status_code == 409 and "cannot be marked loaded" in again.text


async def test_an_unknown_delivery_is_a_page_saying_so(pages):
    await pages.sign_in()
    answer = await pages.client.get("/deliveries/999")
    assert answer.status_code == 404 and "There is no delivery #999." in answer.text


async def test_the_same_form_sent_twice_makes_one_delivery(pages):
    await pages.sign_in()
    form = (await pages.client.get("/deliveries/new")).text
    key = re.search(r'name="request_key" value="([0-9a-f]+)"', form).group(1)
    first = await submit(pages, request_key=key)
    again = await submit(pages, request_key=key)  # a double click, or a retry after a drop
    assert first.status_code == again.status_code == 303
    assert first.headers["location"] == again.headers["location"]
    other = await submit(pages, request_key=key[::-1])  # another form: another delivery
    assert other.headers["location"] != first.headers["location"]
    assert len(await pages.deliveries()) == 2
    fresh = (await pages.client.get("/deliveries/new")).text
    assert f'value="{key}"' not in fresh  # each form its own key


async def test_the_front_page_is_the_sign_in_form_then_the_deliveries(pages):
    front = await pages.client.get("/")
    assert front.status_code == 200 and 'name="password"' in front.text
    await pages.sign_in()
    signed_in = await pages.client.get("/")
    assert signed_in.status_code == 303 and signed_in.headers["location"] == "/deliveries"
    assert 'href="/deliveries"' in signed_in.text  # a page to follow, not an empty body
