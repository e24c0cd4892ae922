"""The contract against generated requests (issue 15): schemathesis over the app's own
`/openapi.json`, served by uvicorn on each database, with a staff key, an admin key and a robot
token; no server error, no response outside its schema, no undocumented status."""

from __future__ import annotations

import asyncio

import httpx
import hypothesis
import schemathesis
from hypothesis import HealthCheck, Phase
from schemathesis.checks import (
    not_a_server_error,
    response_schema_conformance,
    status_code_conformance,
)
from sse_starlette.sse import AppStatus

from server.app import create_app
from server.services import robots, staff
from tests.server.conftest import load_test_maze
from tests.server.test_stream import LiveServer

CASES_PER_OPERATION = 15  # in each mode: valid requests, then requests the schema refuses
MODES = [schemathesis.GenerationMode.POSITIVE, schemathesis.GenerationMode.NEGATIVE]
CHECKS = [not_a_server_error, response_schema_conformance, status_code_conformance]
NOT_GENERATED = {"GET /api/v1/stream"}  # an endless event stream: tested in test_stream.py
ADMIN_CALLS = {"POST /api/v1/robots", "POST /api/v1/map/tunnels/{tunnel_id}/close",
               "POST /api/v1/map/tunnels/{tunnel_id}/open"}  # fmt: skip


def credentials(app, clock) -> dict[str, object]:
    """A staff key, an admin key and a robot's id and token."""
    with app.state.session_factory() as session:
        _row, staff_key = staff.create_api_key(session=session, name="staff", admin=False,
                                               now=clock())  # fmt: skip
        _row, admin_key = staff.create_api_key(session=session, name="admin", admin=True,
                                               now=clock())  # fmt: skip
        robot, token = robots.create_robot(session=session, name="fuzzed", home="B1", now=clock())
    return {"staff": staff_key, "admin": admin_key, "robot": (robot.id, token)}


def run_operation(operation, mode, base_url: str, keys: dict) -> tuple[int, list[str]]:
    """Runs the operation's generated cases in one mode; its case count and failures."""
    label = f"{operation.method.upper()} {operation.path} ({mode.value})"
    robot_id, token = keys["robot"]
    admin = f"{operation.method.upper()} {operation.path}" in ADMIN_CALLS
    key = keys["admin"] if admin else keys["staff"]
    robot_call = operation.path.startswith("/api/v1/robots/{robot_id}/")
    headers = {"Authorization": f"Bearer {token if robot_call else key}"}
    count, failures = 0, []

    @hypothesis.given(case=operation.as_strategy(generation_mode=mode))
    @hypothesis.settings(max_examples=CASES_PER_OPERATION, deadline=None, derandomize=True,
                         database=None, phases=[Phase.explicit, Phase.generate],
                         suppress_health_check=list(HealthCheck))  # fmt: skip
    def generated(case):
        nonlocal count
        count += 1
        if robot_call and count % 2:  # half of a robot's calls on its own path: the batch sees them
            case.path_parameters = {**(case.path_parameters or {}), "robot_id": robot_id}
        try:
            case.call_and_validate(base_url=base_url, headers=headers, checks=CHECKS)
        except Exception as exc:  # every failure is collected and reported
            failures.append(f"{label}: {exc}"[:2000])

    try:
        generated()
    except hypothesis.errors.Unsatisfiable:  # nothing to make invalid (no parameters, no body)
        assert mode is schemathesis.GenerationMode.NEGATIVE, label
    return count, failures


async def test_generated_requests_find_no_error(settings, clock):
    app = create_app(settings, clock=clock)
    server = LiveServer(app)
    await server.start()
    try:
        load_test_maze(app, clock)
        keys = credentials(app, clock)
        async with httpx.AsyncClient(base_url=server.url) as client:
            spec = (await client.get("/openapi.json")).json()
        cases, failures = await asyncio.to_thread(run_all, spec, server.url, keys)
    finally:
        server.stop()
        server.thread.join(15)
        AppStatus.should_exit = False  # sse-starlette's flag is process-wide
    print(f"schemathesis: {cases} cases, {len(failures)} failures")
    assert failures == [], "\n\n".join(failures)
    assert cases >= 20 * CASES_PER_OPERATION


def run_all(spec: dict, base_url: str, keys: dict) -> tuple[int, list[str]]:
    """Every operation's cases, one operation after another."""
    schema = schemathesis.openapi.from_dict(spec)
    cases, failures = 0, []
    for result in schema.get_all_operations():
        operation = result.ok()
        if f"{operation.method.upper()} {operation.path}" in NOT_GENERATED:
            continue
        for mode in MODES:
            count, found = run_operation(operation, mode, base_url, keys)
            cases += count
            failures += found
    return cases, failures
