"""Statistics and plots of reasoning-cycle records (`hermes agent stats`)."""

from __future__ import annotations

import json
import statistics

STAGES = ("sense_ns", "deliberate_ns", "act_ns")


def load_records(path) -> list[dict]:
    """Reads the JSON-lines cycle records; a line that is not one raises ValueError (file:line)."""
    records = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError as exc:
                raise ValueError(f"{path}:{n}: not JSON: {exc.msg} (column {exc.colno})") from None
            if not isinstance(record, dict) or any(
                    not isinstance(record.get(k), (int, float)) for k in STAGES):
                raise ValueError(f"{path}:{n}: not a cycle record (needs {', '.join(STAGES)})")
            records.append(record)
    return records


def percentile(sorted_values: list, q: float) -> float:
    """The q-th percentile (0-100) by nearest rank."""
    if not sorted_values:
        return 0.0
    k = max(0, min(len(sorted_values) - 1, round(q / 100 * (len(sorted_values) - 1))))
    return sorted_values[k]


def _line(name: str, values_ns: list) -> str:
    v = sorted(x / 1000 for x in values_ns)
    std = statistics.pstdev(v) if len(v) > 1 else 0.0
    return (f"{name:<11} mean {statistics.fmean(v):8.2f}  std {std:8.2f}"
            f"  p50 {percentile(v, 50):8.2f}  p90 {percentile(v, 90):8.2f}"
            f"  p99 {percentile(v, 99):8.2f}  max {v[-1]:9.2f}")


def summarise(records: list[dict], slowest: int = 5) -> str:
    """A table of per-stage times in microseconds, and the slowest cycles."""
    totals = [r["sense_ns"] + r["deliberate_ns"] + r["act_ns"] for r in records]
    lines = [f"{len(records)} reasoning cycles (times in microseconds)"]
    lines += [_line(stage.removesuffix("_ns"), [r[stage] for r in records]) for stage in STAGES]
    lines.append(_line("total", totals))
    ranked = sorted(zip(totals, records, strict=True), key=lambda tr: -tr[0])[:slowest]
    lines.append(f"slowest {len(ranked)} cycles:")
    for total, r in ranked:
        lines.append(f"  cycle {r['cycle']}: {total / 1000:.1f} us, event {r['event']}, "
                     f"action {r['action']}")
    return "\n".join(lines)


def plot_stages(records: list[dict], png_path: str) -> None:
    """Draws a histogram of each stage's time (log scale) into a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(STAGES), figsize=(12, 3.5), sharey=True)
    for ax, stage in zip(axes, STAGES, strict=True):
        values = [max(r[stage] / 1000, 0.01) for r in records]
        ax.hist(values, bins=60, log=True, color="#3b6ea5")
        ax.set_title(stage.removesuffix("_ns"))
        ax.set_xlabel("time per cycle [us]")
    axes[0].set_ylabel("cycles")
    fig.suptitle(f"Reasoning-cycle time per stage ({len(records)} cycles)")
    fig.tight_layout()
    fig.savefig(png_path, dpi=110)
    plt.close(fig)
