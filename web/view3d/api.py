"""The dispatch server's staff API as the 3D view uses it: headers, errors, the map."""

from __future__ import annotations

from typing import Any

import httpx

from server.protocol import API_PREFIX


class ViewError(RuntimeError):
    """The view cannot start: the server is unreachable, refuses the key, or has no map."""


def staff_headers(key: str | None) -> dict[str, str]:
    """The headers that authenticate the view (a staff API key), if it has one."""
    return {"Authorization": f"Bearer {key}"} if key else {}


def problem_of(response: httpx.Response) -> str:
    """What the server said was wrong with a request, in one line."""
    try:
        detail = response.json()["error"]
        message = f"{detail['code']}: {detail['message']}"
    except (ValueError, KeyError, TypeError):
        message = response.text[:200] or response.reason_phrase
    return f"{response.request.url.path} answered {response.status_code} ({message})"


def fetch_map(server_url: str, key: str | None, timeout_s: float = 10.0) -> dict[str, Any]:
    """The map in use on the server (`GET /api/v1/map`), or a ViewError saying why not."""
    url = f"{server_url.rstrip('/')}{API_PREFIX}/map"
    try:
        response = httpx.get(url, headers=staff_headers(key), timeout=timeout_s)
    except httpx.HTTPError as exc:
        raise ViewError(f"cannot reach the server at {server_url}: {exc}") from exc
    if response.status_code != 200:
        hint = " (pass a staff API key with --key)" if response.status_code == 401 else ""
        raise ViewError(problem_of(response) + hint)
    return response.json()
