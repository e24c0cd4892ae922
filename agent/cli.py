"""`hermes agent ...`: replay a perception script, run a program, summarise cycle records."""

from __future__ import annotations

import argparse
import sys

PERCEPT_ORDERS = """\
percept orders (--percept-order):
  jason    Jason 3.2.2's order, so that a replay agrees with Jason's traces: all -p events
           first, in the order of the belief base's percept hash set, each only where a plan
           is relevant or a pending .wait listens; then every +p event, relevant plan or not,
           in the order of a fresh java.util.HashSet of the tick's percepts (agent/
           jason_percept_order.py says how).
  arrival  the same events, but the +p ones in the order the line lists the percepts: for
           hosts that do not need Jason's order and want the one they gave.
"""


def register(subparsers) -> None:
    """Adds `hermes agent replay|stats` to the console script."""
    agent = subparsers.add_parser("agent", help="the AgentSpeak interpreter",
                                  description="Run and inspect AgentSpeak (Jason dialect) agents.")
    sub = agent.add_subparsers(dest="agent_command", metavar="SUBCOMMAND")
    _add_replay(sub)
    _add_stats(sub)
    agent.set_defaults(handler=lambda args: agent.print_help() or 2)


def _add_replay(sub) -> None:
    replay = sub.add_parser(
        "replay", help="replay a perception script (one line per tick) and print the actions",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Follows the conformance replay protocol: for each tick, set that line's "
                    "percepts, run reasoning\ncycles until an action, idleness or 100 cycles; "
                    "prints '<tick> <action term>' for each tick that\nissued an action.",
        epilog=PERCEPT_ORDERS)
    replay.add_argument("program", help="the agent program (.asl)")
    replay.add_argument("percepts", help="the perception script, one ';'-separated line per tick")
    replay.add_argument("--out", help="write the trace here instead of standard output")
    replay.add_argument("--record", metavar="JSONL",
                        help="write one JSON record per reasoning cycle (stage times, choices)")
    replay.add_argument("--percept-order", choices=("jason", "arrival"), default="jason",
                        help="how the events of percepts that change in the same cycle are "
                             "ordered (default jason; see below)")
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


def _replay(args) -> int:
    from .lexer import AgentSyntaxError
    from .replay import load_agent, replay
    from .stdlib import UnknownInternalAction

    try:
        agent = load_agent(args.program, output=lambda text: print(text, file=sys.stderr),
                           record=bool(args.record), percept_order=args.percept_order)
    except (AgentSyntaxError, UnknownInternalAction) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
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
