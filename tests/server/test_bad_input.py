"""Every bad request gets a 4xx with the contract's error body and the field concerned."""

from __future__ import annotations

import pytest


def assert_error(response, status: int, code: str | None = None, field: str | None = None):
    assert response.status_code == status, response.text
    error = response.json()["error"]
    assert error["message"]
    if code is not None:
        assert error["code"] == code
    if field is not None:
        assert error["field"] == field
    return error


async def test_malformed_json_is_a_422_naming_the_body(hermes):
    robot = hermes.add_robot("r1")
    response = await hermes.client.post(
        robot.path("beacon"),
        content=b'{"beacon": "I1",',
        headers={**robot.headers, "content-type": "application/json"},
    )
    assert_error(response, 422, "malformed_json", "body")


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"beacon": 3}, "beacon"),
        ({}, "beacon"),
        ({"beacon": "I1", "rssi_dbm": "loud"}, "rssi_dbm"),
        ({"beacon": "I1", "colour": "red"}, "colour"),
    ],
)
async def test_wrong_types_in_a_beacon_report_name_the_field(hermes, body, field):
    robot = hermes.add_robot("r1")
    response = await hermes.client.post(robot.path("beacon"), json=body, headers=robot.headers)
    assert_error(response, 422, "validation_error", field)


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"layer": "x", "battery": 1.5, "docked": False}, "battery"),
        ({"layer": "x", "battery": 0.5, "docked": "maybe"}, "docked"),
        ({"layer": "x", "battery": 0.5, "docked": False, "pose": {"x": 1}}, "pose.y"),
    ],
)
async def test_wrong_state_reports_name_the_field(hermes, body, field):
    robot = hermes.add_robot("r1")
    response = await hermes.client.post(robot.path("state"), json=body, headers=robot.headers)
    assert_error(response, 422, "validation_error", field)


async def test_unknown_beacon_is_refused(hermes):
    robot = hermes.add_robot("r1")
    response = await hermes.client.post(
        robot.path("beacon"), json={"beacon": "Z9"}, headers=robot.headers
    )
    error = assert_error(response, 422, "unknown_beacon", "beacon")
    assert "Z9" in error["message"]
    state = {"layer": "x", "battery": 0.5, "docked": False, "last_beacon": "Z9"}
    response = await hermes.client.post(robot.path("state"), json=state, headers=robot.headers)
    assert_error(response, 422, "unknown_beacon", "last_beacon")


async def test_unknown_event_type_is_refused(hermes):
    robot = hermes.add_robot("r1")
    response = await hermes.client.post(
        robot.path("events"), json={"type": "exploded"}, headers=robot.headers
    )
    assert_error(response, 422, "validation_error", "type")


@pytest.mark.parametrize(
    ("change", "field", "code"),
    [
        ({"pickup": "Atlantis"}, "pickup", "unknown_building"),
        ({"destination": "Narnia"}, "destination", "unknown_building"),
        ({"destination": "Building 2"}, "destination", "invalid"),
        ({"priority": "asap"}, "priority", "validation_error"),
        ({"sender": ""}, "sender", "validation_error"),
        ({"recipient": None}, "recipient", "validation_error"),
    ],
)
async def test_bad_deliveries_are_refused_with_the_field(hermes, change, field, code):
    body = {
        "sender": "a",
        "recipient": "b",
        "pickup": "Building 2",
        "destination": "Building 4",
        **change,
    }
    response = await hermes.staff_post("/api/v1/deliveries", body)
    assert_error(response, 422, code, field)
    listing = await hermes.client.get("/api/v1/deliveries", headers=hermes.staff)
    assert listing.json() == []  # nothing half-stored


async def test_unknown_ids_are_404(hermes):
    assert_error(
        await hermes.client.get("/api/v1/deliveries/999", headers=hermes.staff),
        404,
        "not_found",
        "delivery_id",
    )
    assert_error(
        await hermes.client.get("/api/v1/robots/999", headers=hermes.staff),
        404,
        "not_found",
        "robot_id",
    )
    assert_error(await hermes.staff_post("/api/v1/deliveries/999/loaded"), 404)
    assert_error(await hermes.client.get("/api/v1/nowhere", headers=hermes.staff), 404)


async def test_non_numeric_ids_are_422(hermes):
    response = await hermes.client.get("/api/v1/deliveries/abc", headers=hermes.staff)
    assert_error(response, 422, "validation_error", "delivery_id")


async def test_wrong_method_is_405_with_the_error_body(hermes):
    response = await hermes.client.put("/api/v1/deliveries", headers=hermes.staff)
    assert_error(response, 405, "method_not_allowed")


async def test_unknown_status_filter_is_422(hermes):
    response = await hermes.client.get("/api/v1/deliveries?status=lost", headers=hermes.staff)
    assert_error(response, 422, "validation_error", "status")


async def test_confirming_out_of_order_is_a_conflict(hermes):
    delivery = await hermes.submit()
    response = await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/loaded")
    error = assert_error(response, 409, "bad_status")
    assert "queued" in error["message"]
    response = await hermes.staff_post(f"/api/v1/deliveries/{delivery['id']}/received")
    assert_error(response, 409, "bad_status")


async def test_the_openapi_document_describes_the_contract(hermes):
    spec = (await hermes.client.get("/openapi.json")).json()
    for path in (
        "/api/v1/robots/{robot_id}/request_trip",
        "/api/v1/robots/{robot_id}/beacon",
        "/api/v1/robots/{robot_id}/state",
        "/api/v1/robots/{robot_id}/events",
        "/api/v1/deliveries",
        "/api/v1/deliveries/{delivery_id}/cancel",
        "/api/v1/map",
        "/api/v1/robots",
        "/api/v1/stream",
    ):
        assert path in spec["paths"], path
    assert (await hermes.client.get("/docs")).status_code == 200
