"""The dispatcher's part in an isolated trial, as the paper's evaluation played it.

`TrialDispatcher` is a `robot_client.link.Link`: the robot client talks to it as it would to
the server. A trip request is answered `start` with the trial's leg; the beacon the trial is
about is answered with the trial's instruction, the one behind the robot with `none` (its
manoeuvre is done), each with the node that comes next, as the server names it; any other
beacon with `none`. The answers
come in the next control period, as a lock-step run's server answers do.
"""

from __future__ import annotations


class TrialDispatcher:
    """Answers one robot's calls for one trial; keeps what the robot reported."""

    def __init__(self, leg_to: str, answers: dict[str, tuple[str, str | None]]) -> None:
        self.leg_to, self.answers = leg_to, dict(answers)
        self.beacons: list[str] = []  # every beacon reported, in order
        self.events: list[tuple[str, str | None, str]] = []
        self.state: dict | None = None  # the last heartbeat
        self._sent: list[tuple[str, dict, dict]] = []
        self._answered: list[tuple[str, dict, dict]] = []

    def request_trip(self, not_before_s: float = 0.0) -> None:
        """Starts the trial's leg."""
        answer = {"instruction": "start", "trip_id": "experiment",
                  "leg": {"kind": "delivery", "to": self.leg_to}}
        self._sent.append(("request_trip", answer, {}))

    def report_beacon(self, beacon: str, rssi_dbm: float | None) -> None:
        """The trial's instruction at its beacon, `none` elsewhere."""
        self.beacons.append(beacon)
        instruction, following = self.answers.get(beacon, ("none", None))
        answer = {"instruction": instruction, "node": beacon, "next": following,
                  "trip_id": "experiment"}
        self._sent.append(("beacon", answer, {"beacon": beacon, "rssi_dbm": rssi_dbm}))

    def report_event(self, kind: str, node: str | None = None, detail: str = "") -> None:
        """Keeps a body event (docked, undocked, bumped, error)."""
        self.events.append((kind, node, detail))

    def report_state(self, state: dict) -> None:
        """Keeps the latest heartbeat."""
        self.state = state

    def pump(self) -> None:
        """What was asked this period is answered by the next."""
        self._answered += self._sent
        self._sent = []

    def take_answers(self) -> list[tuple[str, dict, dict]]:
        """The answers since the last call."""
        out, self._answered = self._answered, []
        return out

    async def settle(self) -> None:
        """Nothing is ever under way."""
