"""`hermes experiment`: the seed paper's evaluation of the robot's behaviours, reproduced.

Only argparse and the stdlib at module level (and the behaviours' names): the agent and the
simulator load in the handler.
"""

from __future__ import annotations

import argparse

from robot_client.experiment.behaviours import BEHAVIOURS

EPILOG = """\
spots (found from the map's geometry; a map without one for a behaviour says so):
  wall_following   the longest straight hallways clear of obstacles (up to 30 m): success
                   when the robot drives the run with its true distance to the right-hand
                   wall within the setpoint +- 0.05 m all along, without a collision
  intersection_*   4 m before each intersection where forward, l_turn, r_turn or u_turn
                   leads into a tunnel; at the node's beacon the robot is told that turn
                   (the experiment plays the dispatcher, as the paper's evaluation did):
                   success when the first branch it gets 2 m into is the instructed one,
                   heading along it
  docking          4 m before each dock (or as far as its dead end allows), told `dock` at
                   its beacon: success when the body reports it docked
  collision        a hallway with a 0.25 m cylinder placed across the robot's line 2.5 m
                   ahead: success when it touches it, recovers and is 1.5 m past it, heading
                   along the hallway
Each trial is seeded (start pose spread, sensor noise, the agent's generator): the same seed
gives the same run. Reasoning-cycle stage times are wall-clock measurements of every cycle.

--json FILE writes {"behaviours": {NAME: {"trials": n, "successes": k, ...}},
"wall_distance_m": {"mean": m, "std": s}, "reasoning_us": {...}}; --out DIR draws
success.png, wall_distance.png and reasoning.png there.
"""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Adds the `experiment` command."""
    parser = subparsers.add_parser(
        "experiment", help="run the paper's evaluation: each behaviour's success rate, the wall "
        "distance and the reasoning-cycle times",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Places a simulated robot running the Hermes agent (agent/programs/"
        "hermes.asl, the real\nrobot client and perception) at key spots of a map, in seeded, "
        "noisy trials in lock-step\nwith the simulator, and reports per behaviour the success "
        "rate, the wall distance against\nthe setpoint, and the reasoning cycle's stage times; "
        "progress is printed per behaviour.",
        epilog=EPILOG)
    parser.add_argument("--trials", type=_positive_int, default=30,
                        help="trials per behaviour (default 30)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--map", default="carleton", help="a map file, or a shipped map's name "
                        "(test-maze, carleton); default: carleton")
    parser.add_argument("--json", metavar="FILE", help="write the figures to this JSON file")
    parser.add_argument("--out", metavar="DIR", help="draw the PNG plots into this directory")
    parser.add_argument("--behaviour", action="append", choices=BEHAVIOURS, metavar="NAME",
                        help="run only this behaviour (repeatable; default all: "
                        + ", ".join(BEHAVIOURS) + ")")
    parser.add_argument("--config", metavar="TOML", help="the robot's configuration (default: "
                        "robot_client/robot.toml)")
    parser.set_defaults(handler=_experiment)


def _experiment(args) -> int:
    from robot_client.experiment.run import experiment_command

    return experiment_command(args)


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, not {value}")
    return value
