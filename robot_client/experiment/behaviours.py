"""The behaviours the experiment measures (stdlib only: `hermes --help` lists them)."""

BEHAVIOURS = ("wall_following", "intersection_forward", "intersection_left",
              "intersection_right", "intersection_u_turn", "docking", "collision")
MANOEUVRES = {"intersection_forward": "forward", "intersection_left": "l_turn",
              "intersection_right": "r_turn", "intersection_u_turn": "u_turn"}
