"""Registering a fleet's robots with the server (admin key), or reusing robots of the same
names, whose tokens are kept in a local JSON file (the server shows a token only once)."""

from __future__ import annotations

import json
from pathlib import Path

import httpx

from robot_client.fleet import Registered
from server.protocol import API_PREFIX


class RegistryError(RuntimeError):
    """The server refused, or a robot exists whose token this machine does not have."""


async def destinations(client: httpx.AsyncClient, key: str) -> list[str]:
    """The map's destination nodes (the docks), in the server's order."""
    answer = await _get(client, key, f"{API_PREFIX}/map")
    return [n["name"] for n in answer["nodes"] if n["kind"] == "destination"]


async def register(client: httpx.AsyncClient, key: str, names: list[str], homes: list[str],
                   tokens_file: Path | None = None) -> list[Registered]:
    """Each named robot, created at its home dock or reused with its stored token."""
    tokens = _read_tokens(tokens_file)
    existing = {r["name"]: r for r in await _get(client, key, f"{API_PREFIX}/robots")}
    out = []
    for name, home in zip(names, homes, strict=True):
        if name in existing:
            if name not in tokens:
                raise RegistryError(f"robot {name!r} exists on the server but its token is not "
                                    f"in {tokens_file}; choose other names")
            row = existing[name]
            out.append(Registered(row["id"], name, tokens[name], row["home"] or home))
            continue
        created = await _post(client, key, f"{API_PREFIX}/robots", {"name": name, "home": home})
        tokens[name] = created["token"]
        out.append(Registered(created["id"], name, created["token"], home))
    _write_tokens(tokens_file, tokens)
    return out


async def _get(client: httpx.AsyncClient, key: str, path: str):
    response = await client.get(path, headers={"Authorization": f"Bearer {key}"})
    return _json(response, path)


async def _post(client: httpx.AsyncClient, key: str, path: str, body: dict):
    response = await client.post(path, json=body, headers={"Authorization": f"Bearer {key}"})
    return _json(response, path)


def _json(response: httpx.Response, path: str):
    if response.status_code >= 400:
        raise RegistryError(f"{path}: HTTP {response.status_code}: {response.text[:300]}")
    return response.json()


def _read_tokens(path: Path | None) -> dict[str, str]:
    if path is None or not path.exists():
        return {}
    return json.loads(path.read_text())


def _write_tokens(path: Path | None, tokens: dict[str, str]) -> None:
    if path is not None:
        path.write_text(json.dumps(tokens, indent=1, sort_keys=True) + "\n")
        path.chmod(0o600)
