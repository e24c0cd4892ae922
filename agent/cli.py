"""`hermes agent ...`: replay a perception script, run a program, summarise cycle records."""

from __future__ import annotations

import argparse
import sys


def register(subparsers) -> None:
    """Adds `hermes agent replay|stats|probe-order` to the console script."""
    agent = subparsers.add_parser("agent", help="the AgentSpeak interpreter",
                                  description="Run and inspect AgentSpeak (Jason dialect) agents.")
    sub = agent.add_subparsers(dest="agent_command", metavar="SUBCOMMAND")
    _add_replay(sub)
    _add_stats(sub)
    _add_probe(sub)
    agent.set_defaults(handler=lambda args: agent.print_help() or 2)


def _add_replay(sub) -> None:
    replay = sub.add_parser(
        "replay", help="replay a perception script (one line per tick) and print the actions",
        description="Follows the conformance replay protocol: for each tick, set that line's "
                    "percepts, run reasoning cycles until an action, idleness or 100 cycles; "
                    "prints '<tick> <action term>' for each tick that issued an action.")
    replay.add_argument("program", help="the agent program (.asl)")
    replay.add_argument("percepts", help="the perception script, one ';'-separated line per tick")
    replay.add_argument("--out", help="write the trace here instead of standard output")
    replay.add_argument("--record", metavar="JSONL",
                        help="write one JSON record per reasoning cycle (stage times, choices)")
    replay.add_argument("--percept-order", choices=("jason", "arrival"), default="jason",
                        help="order of the +p events of percepts that appear in the same cycle: "
                             "Jason's hash-set order (default) or the order of the line")
    replay.set_defaults(handler=_replay)


def _add_stats(sub) -> None:
    stats = sub.add_parser(
        "stats", help="summarise cycle records (mean, std, percentiles, slowest) and plot them",
        description="Reads the JSON lines written by 'hermes agent replay --record' and prints "
                    "per-stage statistics; draws the distribution per stage as a PNG.")
    stats.add_argument("records", help="a JSON-lines file of cycle records")
    stats.add_argument("--png", help="where to draw the per-stage distribution (default: "
                                     "RECORDS with .png)")
    stats.add_argument("--slowest", type=int, default=5, help="how many slowest cycles to list")
    stats.set_defaults(handler=_stats)


def _add_probe(sub) -> None:
    probe = sub.add_parser(
        "probe-order", help="find which orders of simultaneous percepts reproduce a trace",
        description="Replays a perception script against a reference trace (e.g. Jason's). At "
                    "every cycle where several percepts appear together, tries each order of "
                    "their +p events in a forked copy that runs ahead, keeps the order that "
                    "agrees longest, and reports where the order decided the outcome. 100% "
                    "agreement means every other part of the semantics matched the reference.")
    probe.add_argument("program", help="the agent program (.asl)")
    probe.add_argument("percepts", help="the perception script")
    probe.add_argument("reference", help="the reference trace ('<tick> <action>' lines)")
    probe.add_argument("--window", type=int, default=40, metavar="TICKS",
                       help="ticks each candidate order replays ahead (default 40)")
    probe.add_argument("--show", type=int, default=10, metavar="N",
                       help="how many decisive cycles to list (default 10)")
    probe.add_argument("--json", metavar="FILE", help="write every decision here as JSON")
    probe.set_defaults(handler=_probe)


def _replay(args) -> int:
    from .lexer import AgentSyntaxError
    from .replay import load_agent, replay
    from .stdlib import UnknownInternalAction

    try:
        agent = load_agent(args.program, output=lambda text: print(text, file=sys.stderr),
                           record=bool(args.record))
    except (AgentSyntaxError, UnknownInternalAction) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.percept_order == "arrival":
        agent.percept_event_order = agent.arrival_order
    with open(args.percepts) as lines, (open(args.out, "w") if args.out else _stdout()) as out:
        try:
            for tick, action in replay(agent, lines, source=args.percepts):
                out.write(f"{tick} {action}\n")
        except AgentSyntaxError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
    if args.record:
        n = agent.recorder.write_jsonl(args.record)
        print(f"wrote {n} cycle records to {args.record}", file=sys.stderr)
    return 0


def _probe(args) -> int:
    import json

    from .orderprobe import probe, read_trace
    from .replay import load_agent

    try:
        reference = read_trace(args.reference)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    agent = load_agent(args.program, output=lambda text: None)
    with open(args.percepts) as f:
        lines = f.read().splitlines()
    result = probe(agent, lines, reference, window=args.window)
    decisive = result.decisive
    print(f"{args.program} on {args.percepts} against {args.reference}")
    print(f"cycles with simultaneous +p events: {len(result.decisions)}; "
          f"where their order decided the outcome: {len(decisive)}")
    if decisive:
        jason = sum(d.jason_order_agrees for d in decisive)
        arrival = sum(d.arrival_order_agrees for d in decisive)
        print(f"  there, Jason's hash-set order agrees at {jason}, the arrival order at {arrival}")
    pct = 100.0 * result.agreed / result.compared if result.compared else 100.0
    print(f"agreement with the best orders: {result.agreed}/{result.compared} action ticks "
          f"({pct:.2f}%)")
    for d in decisive[: args.show]:
        best = " < ".join(d.events[i] for i in d.agreeing[0])
        print(f"  tick {d.tick}: {best}")
    if args.json:
        with open(args.json, "w") as out:
            json.dump([{"tick": d.tick, "events": d.events, "arrival": d.arrival,
                        "agreeing": d.agreeing, "decisive": d.decisive}
                       for d in result.decisions], out, indent=1)
    return 0


def _stdout():
    import contextlib

    return contextlib.nullcontext(sys.stdout)


def _stats(args) -> int:
    from .cycle_stats import load_records, plot_stages, summarise

    try:
        records = load_records(args.records)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if not records:
        print(f"error: {args.records} holds no cycle records", file=sys.stderr)
        return 1
    print(summarise(records, slowest=args.slowest))
    png = args.png or str(args.records).rsplit(".", 1)[0] + ".png"
    plot_stages(records, png)
    print(f"plot: {png}")
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(prog="hermes")
    register(parser.add_subparsers())
    a = parser.parse_args()
    sys.exit(a.handler(a))
