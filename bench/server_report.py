"""The tables bench_server.py prints: latencies per call, CPU shares, saturation, the targets."""

from __future__ import annotations

import statistics
from collections import defaultdict

CALLS = ("state", "beacon", "request_trip", "events", "submit", "(bare)")
# the targets (issue 12), at 500 robots: beacon p99 as the robot sees it <= the machine floor's
# p99 + 10 ms, in the app <= 10 ms; state throughput >= the bare FastAPI endpoint's; submit to
# assigned p99 <= the floor's p99 + 30 ms
BEACON_OVER_FLOOR_MS, BEACON_IN_APP_MS, STATE_SHARE, ASSIGNED_OVER_FLOOR_MS = 10.0, 10.0, 1.0, 30.0


def percentile(values: list[float], q: float) -> float:
    """The q-th percentile (0..100) by nearest rank."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, round(q / 100 * len(ordered)) - 1))]


def _ms(values: list[float], q: float) -> str:
    return f"{percentile(values, q) * 1000:8.2f}" if values else f"{'-':>8}"


def _call_rows(backend: str, robots: int, fleet: dict) -> None:
    for kind in CALLS:
        samples = fleet["samples"].get(kind, [])
        if not samples:
            continue
        app = fleet["app"].get(kind, [])
        rate = len(samples) / fleet["elapsed_s"]
        print(
            f"{backend:9} {robots:6d} {kind:13} {rate:8.1f} {_ms(samples, 50)} {_ms(samples, 99)} "
            f"{_ms(app, 50)} {_ms(app, 99)} {fleet['errors'].get(kind, 0):6d}"
        )


def _fleet_notes(backend: str, robots: int, fleet: dict) -> None:
    waits, lag, cpu = fleet["submit_to_assigned"], fleet["samples"]["(load loop lag)"], fleet["cpu"]
    if waits:
        print(f"{backend:9} {robots:6d} {'submit->assigned':16} {_assignment(fleet, waits)}")
    print(
        f"{backend:9} {robots:6d} {'cpu (cores)':16} server {cpu['server']:.2f}, "
        f"load process {cpu['load']:.2f}, whole machine {cpu['machine']:.2f} of 2; "
        f"load loop lag p99 {percentile(lag, 99) * 1000:.1f} ms"
    )
    if stall := fleet["samples"].get("(machine stall)"):
        print(
            f"{backend:9} {robots:6d} {'machine stall':16} an idle thread's 10 ms sleep woke "
            f"late by p50 {_ms(stall, 50).strip()} ms, p99 {_ms(stall, 99).strip()} ms, "
            f"max {max(stall) * 1000:.1f} ms (n={len(stall)})"
        )


def _assignment(fleet: dict, waits: list[float]) -> str:
    """How long deliveries waited for a robot: those the submission itself assigned (the
    staff's answer already says so: the submit call's latency), and those that waited."""
    at_once, later = [w for w in waits if w == 0], [w for w in waits if w > 0]
    submit = fleet["samples"].get("submit", [])
    line = f"n={len(waits)}: {len(at_once)} assigned by the submission itself"
    if at_once and submit:
        line += f" (submit p50 {_ms(submit, 50).strip()} ms, p99 {_ms(submit, 99).strip()} ms)"
    if later:
        line += (
            f"; {len(later)} waited for a robot: mean {statistics.mean(later):.1f} s, "
            f"p50 {percentile(later, 50):.1f} s, p99 {percentile(later, 99):.1f} s"
        )
    return line


def pooled(fleets: list[dict]) -> dict:
    """The runs of one level as one: their samples pooled, their times and errors summed,
    their CPU shares averaged."""
    if len(fleets) == 1:
        return fleets[0]
    merged: dict = {"elapsed_s": sum(f["elapsed_s"] for f in fleets)}
    for key in ("samples", "app", "errors"):
        merged[key] = defaultdict(list if key != "errors" else int)
        for fleet in fleets:
            for kind, values in fleet[key].items():
                merged[key][kind] += values
    merged["submit_to_assigned"] = [w for f in fleets for w in f["submit_to_assigned"]]
    keys = fleets[0]["cpu"]
    merged["cpu"] = {k: statistics.mean(f["cpu"][k] for f in fleets) for k in keys}
    return merged


def report(
    runs: list[tuple[str, int, list[dict]]],
    saturations: dict[str, dict],
    floors: list[list[float]] = (),
) -> None:
    """Prints the table of figures (each level's runs pooled), the machine floor of each round,
    then the saturation lines and the targets."""
    rows = [(backend, robots, pooled(fleets)) for backend, robots, fleets in runs]
    print()
    print("latencies: client = as the robot sees it; app = inside the app (from x-app-ms)")
    print(
        f"{'backend':9} {'robots':>6} {'call':13} {'req/s':>8} {'p50 ms':>8} {'p99 ms':>8} "
        f"{'app p50':>8} {'app p99':>8} {'errors':>6}"
    )
    for backend, robots, fleet in rows:
        _call_rows(backend, robots, fleet)
        _fleet_notes(backend, robots, fleet)
    print()
    for round_, floor in enumerate(floors, 1):
        line = window_summary(floor)
        print(f"machine floor, round {round_}: a raw ASGI app under uvicorn, {line}")
    for backend, sat in saturations.items():
        print(
            f"{backend:9} saturation: bare endpoint {sat['bare']:.0f} req/s, "
            f"state {sat['state']:.0f} req/s = {sat['state'] / sat['bare'] * 100:.0f}% of bare"
            f" (load process {sat['bare_cpu']['load']:.2f} / {sat['state_cpu']['load']:.2f} "
            f"cores, server {sat['bare_cpu']['server']:.2f} / {sat['state_cpu']['server']:.2f})"
        )
    _targets(runs, saturations, floors)


def window_summary(latencies: list[float]) -> str:
    """`p50 ... ms, p99 ... ms, max ... ms (n=...)` of one window of latencies (in seconds)."""
    p50, p99 = (percentile(latencies, q) * 1000 for q in (50, 99))
    worst = max(latencies) * 1000
    return f"p50 {p50:.2f} ms, p99 {p99:.2f} ms, max {worst:.1f} ms (n={len(latencies)})"


def _targets(runs: list[tuple[str, int, list[dict]]], saturations: dict[str, dict], floors) -> None:
    """One line per target and backend at 500 robots: the figure, its bound, met or missed."""
    print()
    floor = percentile([x for f in floors for x in f], 99) * 1000 if floors else None
    if floor is not None:
        print(f"machine floor p99, all rounds pooled: {floor:.1f} ms")
    for backend, robots, fleets in runs:
        fleet = pooled(fleets)
        if robots != 500 or not fleet["samples"].get("beacon"):
            continue
        runs_note = f" ({len(fleets)} runs pooled)" if len(fleets) > 1 else ""
        beacon = percentile(fleet["samples"]["beacon"], 99) * 1000
        in_app = percentile(fleet["app"]["beacon"], 99) * 1000
        if floor is not None:
            _verdict(backend, "beacon p99 (robot)", beacon, floor + BEACON_OVER_FLOOR_MS,
                     f"floor + {BEACON_OVER_FLOOR_MS:g} ms", runs_note)  # fmt: skip
        _verdict(backend, "beacon p99 (in app)", in_app, BEACON_IN_APP_MS, "", runs_note)
        assigned = _assigned_p99(fleet)
        if floor is not None and assigned is not None:
            _verdict(backend, "submit->assigned p99", assigned, floor + ASSIGNED_OVER_FLOOR_MS,
                     f"floor + {ASSIGNED_OVER_FLOOR_MS:g} ms", runs_note)  # fmt: skip
    for backend, sat in saturations.items():
        share = sat["state"] / sat["bare"]
        verdict = "met" if share >= STATE_SHARE else "MISSED"
        print(f"target {backend:9} state throughput {share * 100:.0f}% of the bare FastAPI "
              f"endpoint (>= {STATE_SHARE * 100:.0f}%): {verdict}")  # fmt: skip


def _assigned_p99(fleet: dict) -> float | None:
    """Submit to assigned, p99 in ms: the submit call's own p99 for the deliveries it assigned
    (its answer comes once they are), the wait for the others; the larger of the two."""
    waits = fleet["submit_to_assigned"]
    if not waits:
        return None
    later = [w for w in waits if w > 0]
    submit = fleet["samples"].get("submit", [])
    figures = [percentile(submit, 99)] if submit and len(later) < len(waits) else []
    figures += [percentile(later, 99)] if later else []
    return max(figures) * 1000


def _verdict(backend: str, name: str, value: float, bound: float, how: str, note: str) -> None:
    verdict = "met" if value <= bound else "MISSED"
    bound_text = f"{bound:.1f} ms" + (f" = {how}" if how else "")
    print(f"target {backend:9} {name} at 500 robots: {value:.1f} ms <= {bound_text}: "
          f"{verdict}{note} (ratio {value / bound:.2f})")  # fmt: skip
