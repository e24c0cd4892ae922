"""The robot's server connection and the fleet's registration, against the real app."""

from __future__ import annotations

import random

import pytest

from robot_client.config import LinkConfig
from robot_client.link import ServerLink
from robot_client.registry import RegistryError, register


def test_retry_delays_double_up_to_the_cap_with_seeded_jitter():
    config = LinkConfig(backoff_first_s=0.5, backoff_max_s=8.0, backoff_jitter=0.25)
    link = ServerLink(None, 1, "t", config, random.Random(7), lambda: 0.0)
    delays = [link.backoff_s(n) for n in range(1, 9)]
    bases = [0.5, 1.0, 2.0, 4.0, 8.0, 8.0, 8.0, 8.0]
    assert all(b * 0.75 <= d <= b * 1.25 for d, b in zip(delays, bases, strict=True))
    assert len(set(delays)) == len(delays)  # jittered
    again = ServerLink(None, 1, "t", config, random.Random(7), lambda: 0.0)
    assert [again.backoff_s(n) for n in range(1, 9)] == delays  # the same seed, the same run


async def test_robots_are_reused_by_name_with_their_kept_tokens(hermes_run, tmp_path):
    hermes = await hermes_run("test-maze")
    tokens = tmp_path / "robots.json"
    first = await register(hermes.client, hermes.key, ["a", "b"], ["B1", "B2"], tokens)
    again = await register(hermes.client, hermes.key, ["a", "b", "c"], ["B3", "B4", "B5"], tokens)
    assert [r.id for r in again[:2]] == [r.id for r in first]
    assert [r.home for r in again] == ["B1", "B2", "B5"]  # a reused robot keeps its home
    with pytest.raises(RegistryError, match="token is not in"):
        await register(hermes.client, hermes.key, ["a"], ["B1"], tmp_path / "other.json")


async def test_a_refused_report_is_dropped_and_the_next_one_goes(hermes_run, tmp_path):
    hermes = await hermes_run("test-maze")
    [robot] = await register(hermes.client, hermes.key, ["r"], ["B1"])
    now = [0.0]
    link = ServerLink(hermes.client, robot.id, robot.token, LinkConfig(), random.Random(1),
                      lambda: now[0])
    link.report_beacon("Nowhere", -60.0)  # not a node of the map: 4xx, retrying cannot help
    link.report_beacon("B1", -60.0)
    for _ in range(3):
        link.pump()
        await link.settle()
    answers = link.take_answers()
    assert [(kind, sent["beacon"]) for kind, _answer, sent in answers] == [("beacon", "B1")]
    assert link.pending == 0 and link.reachable
