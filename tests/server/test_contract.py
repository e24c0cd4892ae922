"""The contract says what really happens (issue 15, finding 7): one error code for every kind of
malformed body, `Allow` on 405, and an OpenAPI document listing every status and credential."""

from __future__ import annotations

import pytest

MALFORMED = [
    b'{"beacon": "I1",',  # cut short
    b'{"beacon": "I1\xff\xfe"}',  # not UTF-8
    b"[" * 100_000 + b"]" * 100_000,  # nested too deep for any parser
]


@pytest.mark.parametrize("body", MALFORMED, ids=["truncated", "invalid-utf8", "deep-nesting"])
async def test_every_malformed_body_is_one_error(hermes, body):
    robot = hermes.add_robot("r1")
    headers = {**robot.headers, "content-type": "application/json"}
    if len(body) > 64 * 1024:  # past the body limit: as deep, within it
        body = b"[" * 30_000 + b"]" * 30_000
    response = await hermes.client.post(robot.path("beacon"), content=body, headers=headers)
    assert response.status_code == 422, response.text
    assert response.json()["error"]["code"] == "malformed_json"
    assert response.json()["error"]["field"] == "body"


async def test_a_wrong_method_names_the_allowed_ones(hermes):
    response = await hermes.client.put("/api/v1/deliveries", headers=hermes.staff)
    assert response.status_code == 405
    allowed = set(response.headers["allow"].replace(" ", "").split(","))
    assert {"GET", "POST"} <= allowed and "PUT" not in allowed


async def test_openapi_lists_every_status_and_credential(hermes):
    spec = (await hermes.client.get("/openapi.json")).json()
    schemes = spec["components"]["securitySchemes"]
    assert schemes["session"] == {**schemes["session"], "in": "cookie", "name": "hermes_session"}
    assert schemes["robotToken"]["scheme"] == schemes["apiKey"]["scheme"] == "bearer"
    beacon = spec["paths"]["/api/v1/robots/{robot_id}/beacon"]["post"]
    assert beacon["security"] == [{"robotToken": []}]
    for status in ("401", "403", "413", "422", "500", "503"):
        schema = beacon["responses"][status]["content"]["application/json"]["schema"]
        assert schema == {"$ref": "#/components/schemas/ErrorBody"}, status
    sign_in = spec["paths"]["/api/v1/session"]["post"]
    assert sign_in["security"] == [] and "429" in sign_in["responses"]
    assert "HTTPValidationError" not in spec["components"]["schemas"]
