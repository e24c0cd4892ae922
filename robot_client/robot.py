"""One robot client: the agent architecture between an AgentSpeak agent, a body and the server.

Every period (0.1 s of the injected clock) `period()` reads the body, merges perception into
one belief update, hands the agent its percepts, runs reasoning cycles until the agent issues
an action (one per period) or has nothing to do, and carries the action out:
- `cmd_vel`, `disable_safety`: synchronous, their result at once;
- `dock`, `undock`: started on the body, their result when the body says the action ended;
- `request_trip`: asynchronous; the server's answer becomes `navigationInstruction(start|none)`,
  or `navigationInstruction(wait)` when the next leg waits for a dock another robot holds.
Each new closest beacon is reported to the server; its answer becomes `navigationInstruction(X)`;
once the next node is the leg's destination, `destinationAhead` is perceived until docked.
Nothing here waits for the network. The link is the server's (`ServerLink`) or any other
instruction source with the same small interface (`robot_client.link.Link`).
"""

from __future__ import annotations

import logging
from collections.abc import Callable

from agent.intentions import ActionExec
from agent.runtime import Agent
from agent.terms import Literal, atom
from robot_client.body import Body
from robot_client.config import RobotConfig
from robot_client.link import Link
from robot_client.mind import mind_summary, standing_beliefs
from robot_client.perception import BeliefUpdate, Perception

log = logging.getLogger("hermes.robot")
MAX_CYCLES_PER_PERIOD = 100
DESTINATION_AHEAD = atom("destinationAhead")
LAYERS = {  # the goal at the bottom of an intention -> the layer it belongs to
    "handleCollision": "collision_handling", "handleDocking": "docking",
    "leaveDock": "undocking", "handleIntersection": "intersection_handling",
    "awaitInstruction": "intersection_handling", "wallFollow": "wall_following",
    "requestTrip": "requesting_trip",
}


class RobotClient:
    """Drives one body with one agent, and keeps the server informed."""

    def __init__(self, name: str, agent: Agent, body: Body, link: Link,
                 config: RobotConfig, clock: Callable[[], float]) -> None:
        self.name, self.agent, self.body, self.link, self.config = name, agent, body, link, config
        self.clock = clock
        self.perception = Perception(config.perception)
        self.pulses: list[Literal] = []  # instruction percepts, present for one period
        self.body_action: tuple[ActionExec, str] | None = None
        self.reported: str | None = None  # the last closest beacon reported
        self.beacons: list[str] = []  # every closest beacon, in order
        self.next_heartbeat_s = 0.0
        self.trip_not_before_s = 0.0
        self.bumped = False
        self.acting_layer, self.quiet_periods = "idle", 0
        self.last: BeliefUpdate | None = None
        self.leg_to: str | None = None  # where the current leg goes
        self.destination_ahead = False  # the next node is the leg's destination
        self.waiting_for: str | None = None  # the held dock the next leg waits for
        self.standing = standing_beliefs(agent)  # its configuration, left out of its mind

    def period(self) -> None:
        """One control period: sense, reason, act, report."""
        readings = self.body.read()
        self.perception.sense(readings)
        update = self.perception.next_update()
        self.last = update
        self._settle_body_action(readings)
        self._take_answers()
        self._track_beacon(update)
        self._note_bump(readings.bumper_pressed)
        ahead = (DESTINATION_AHEAD,) if self.destination_ahead and not readings.docked else ()
        self.agent.perceive(update.percepts + ahead + tuple(self.pulses))
        self.pulses = []
        action = self._reason()
        if action is not None:
            self.acting_layer, self.quiet_periods = layer_of([action.intention]), 0
            self._execute(action)
        else:
            self._note_quiet()
        self._heartbeat(update)
        self.link.pump()

    # ---- reasoning and acting -----------------------------------------------------------------
    def _reason(self) -> ActionExec | None:
        for _ in range(MAX_CYCLES_PER_PERIOD):
            action = self.agent.step()
            if action is not None or self.agent.idle():
                return action
        return None

    def _execute(self, action: ActionExec) -> None:
        term = action.term
        name = term.functor
        if name == "cmd_vel" and len(term.args) == 6:
            self.body.cmd_vel(float(term.args[0]), float(term.args[5]))
            self.agent.feedback(action, True)
        elif name == "disable_safety":
            self.agent.feedback(action, True)
        elif name in ("dock", "undock"):
            getattr(self.body, name)()
            self.body_action = (action, name)
        elif name == "request_trip":
            self.link.request_trip(self.trip_not_before_s)
            self.agent.feedback(action, True)
        else:
            self.agent.feedback(action, False, f"{self.name}: no such action {term}")

    def _settle_body_action(self, readings) -> None:
        """A dock or undock action's result, once the body says it ended."""
        if self.body_action is None:
            return
        action, name = self.body_action
        status = readings.action
        if status is None or status.name != name or status.state == "running":
            return
        self.body_action = None
        ok = status.state == "succeeded"
        self.agent.feedback(action, ok, status.message)
        if ok:
            self.link.report_event("docked" if name == "dock" else "undocked", self.reported)
        else:
            self.link.report_event("error", self.reported, f"{name} failed: {status.message}")

    # ---- the server's answers ------------------------------------------------------------------
    def _take_answers(self) -> None:
        for kind, answer, _sent in self.link.take_answers():
            if kind == "request_trip":
                self._trip_answer(answer)
            elif kind == "beacon":
                self._beacon_answer(answer)

    def _beacon_answer(self, answer: dict) -> None:
        if answer.get("instruction") not in (None, "none"):
            self.pulses.append(Literal("navigationInstruction", (atom(answer["instruction"]),)))
        if self.leg_to is not None and self.leg_to in (answer.get("node"), answer.get("next")):
            self.destination_ahead = True

    def _trip_answer(self, answer: dict) -> None:
        instruction = answer.get("instruction")
        if instruction == "start":
            self.leg_to, self.destination_ahead = answer["leg"]["to"], False
        if instruction == "none":
            self.trip_not_before_s = self.clock() + float(answer.get("retry_after_s", 2.0))
            self.waiting_for = (answer.get("wait") or {}).get("dock")
            instruction = "wait" if self.waiting_for else instruction  # stays docked, asks again
        elif instruction == "start" and self.reported is not None and self._docked():
            self.link.report_beacon(self.reported, None)  # the leg's first instruction
        if instruction == "start":
            self.waiting_for = None
        if instruction in ("start", "none", "wait"):
            self.pulses.append(Literal("navigationInstruction", (atom(instruction),)))

    def _docked(self) -> bool:
        return self.last is not None and self.last.readings.docked

    def _track_beacon(self, update: BeliefUpdate) -> None:
        if update.closest is not None and update.closest[0] != self.reported:
            self.reported = update.closest[0]
            self.beacons.append(self.reported)
            self.link.report_beacon(*update.closest)

    def _note_bump(self, pressed: bool) -> None:
        if pressed and not self.bumped:
            self.link.report_event("bumped", self.reported)
        self.bumped = pressed

    # ---- the heartbeat -------------------------------------------------------------------------
    def announce(self) -> None:
        """Sends the body's state now (before the first period) and starts the call."""
        self._send_state(self.body.read())
        self.link.pump()

    def _heartbeat(self, update: BeliefUpdate) -> None:
        now = self.clock()
        if now < self.next_heartbeat_s:
            return
        self.next_heartbeat_s = now + self.config.link.heartbeat_s
        self._send_state(update.readings)

    def _send_state(self, readings) -> None:
        pose = readings.pose
        self.link.report_state({
            "layer": self.layer(), "battery": 1.0, "docked": readings.docked,
            "last_beacon": self.reported,
            "pose": {"x": round(pose.x_m, 3), "y": round(pose.y_m, 3),
                     "yaw": round(pose.theta_rad, 4)},
            "mind": mind_summary(self.agent, self.layer(), self.standing),
        })

    def _note_quiet(self) -> None:
        """A period without an action: wall following acts every other period (its new
        intention waits for the last one's result), so a layer is idle only after two."""
        self.quiet_periods += 1
        now = layer_of(self.agent.all_intentions())
        if now != "idle" or self.quiet_periods > 1:
            self.acting_layer = now

    def layer(self) -> str:
        """The layer that acted this period (or the highest one with an intention)."""
        return self.acting_layer


def layer_of(intentions) -> str:
    """The highest layer among these intentions (the goals they serve), or `idle`."""
    found = set()
    for i in intentions:
        goals = [im.literal.functor for im in i.stack if im.literal.functor in LAYERS]
        found.add(LAYERS[goals[0]] if goals else "state_update")
    for layer in ("collision_handling", "docking", "undocking", "intersection_handling",
                  "wall_following", "requesting_trip", "state_update"):
        if layer in found:
            return layer
    return "idle"
