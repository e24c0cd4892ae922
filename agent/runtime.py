"""The agent and Jason's reasoning cycle: sense, deliberate, act.

A host drives an `Agent` through a small architecture interface, like Jason's AgArch:
`perceive(literals)` gives the whole percept set (the agent computes the `+p`/`-p` events),
`step()` runs one reasoning cycle and returns the environment action it issued (if any),
and `feedback(action, ok)` reports that action's result whenever the host has it.
"""

from __future__ import annotations

import logging
import random
import time
from collections import deque

from . import body, failure
from .ast import Program
from .belief_update import BeliefUpdate
from .beliefs import SOURCE_SELF, BeliefBase, with_source
from .circumstance import Circumstance
from .compiled import CompiledParts
from .expr import FUNCTIONS
from .intentions import ActionExec, Event, IntendedMeans, Intention
from .rulecache import RuleCache, cacheable_dependencies
from .stats import CycleRecorder
from .stdlib import STDLIB, check_internal_actions
from .terms import Literal
from .unify import rename_free, resolve, unify

log = logging.getLogger("agent")


class Agent(BeliefUpdate, Circumstance, CompiledParts):
    """One AgentSpeak agent: beliefs, plans, events, intentions and its reasoning cycle."""

    def __init__(self, program: Program, *, name: str = "agent", rng: random.Random | None = None,
                 clock=None, internal_actions: dict | None = None, output=None,
                 record: bool = False, percept_order: str = "jason"):
        if percept_order not in ("jason", "arrival"):
            raise ValueError(f"percept_order is 'jason' or 'arrival', not {percept_order!r}")
        self.name = name
        self.percept_order = percept_order
        self.program = program
        self.rng = rng if rng is not None else random.Random(0)
        self.clock = clock if clock is not None else time.monotonic
        self.output = output if output is not None else (lambda text: print(f"[{name}] {text}"))
        self.internal_actions = dict(STDLIB)
        self.internal_actions.update(internal_actions or {})
        self.functions = dict(FUNCTIONS)
        self.functions["math.random"] = (None, lambda *a: self.rng.random() * (a[0] if a else 1))
        check_internal_actions(program, self.internal_actions)
        self.beliefs = BeliefBase()
        self.rule_cache = RuleCache(cacheable_dependencies(program.rules), self.beliefs)
        self.rule_indicators = {rule.head.indicator for rule in program.rules}
        self.plans: dict[tuple, list] = {}
        self.events: deque[Event] = deque()
        self.running: deque[Intention] = deque()
        self.pending_actions: dict[int, ActionExec] = {}
        self.feedback_queue: deque = deque()
        self.waiting: dict[int, tuple] = {}  # intention id -> (wake time, intention)
        self.selected_event: Event | None = None
        self.selected_intention: Intention | None = None
        self.action: ActionExec | None = None
        self.warnings: list[str] = []
        self.cycle = 0
        self.recorder = CycleRecorder() if record else None
        self._contexts: dict = {}  # plan index -> compiled context
        self._rule_bodies: dict = {}  # id(rule) -> compiled body
        self._params: dict = {}  # plan index -> trigger variables (when plain)
        self._options: dict = {}  # trigger key -> [(plan, parameters, compiled context)]
        self._deliberating = False
        self._snapshot: list | None = None  # intention_list() while deliberating
        self._percepts: tuple = ()
        self._percepts_changed = False
        self._load(program)

    # ---- loading -----------------------------------------------------------------------------
    def _load(self, program: Program) -> None:
        for plan in program.plans:
            lit = plan.trigger.literal
            key = (plan.trigger.op, plan.trigger.kind, lit.indicator)
            self.plans.setdefault(key, []).append(plan)
        for rule in program.rules:
            self.beliefs.add_rule(rule)
        for lit in reversed(program.beliefs):
            self.add_belief(with_source(lit, SOURCE_SELF), None)
        for goal in program.goals:
            self.events.append(Event("+", "achieve", with_source(goal, SOURCE_SELF)))

    # ---- the architecture interface ---------------------------------------------------------
    def perceive(self, percepts) -> None:
        """Sets the agent's whole perception (literals); events follow at the next cycle."""
        percepts = tuple(percepts)
        if percepts != self._percepts:
            self._percepts = percepts
            self._percepts_changed = True

    def feedback(self, action: ActionExec, ok: bool = True, reason: str = "") -> None:
        """Reports the result of an environment action issued earlier."""
        self.feedback_queue.append((action, ok, reason))

    def step(self) -> ActionExec | None:
        """Runs one reasoning cycle; returns the environment action issued, if any."""
        if self.recorder is not None:
            return self._recorded_step()
        self.cycle += 1
        if self._percepts_changed:
            self.sense()
        if self.events or self.waiting:
            self.deliberate()
        else:
            self.selected_event = None
        return self.act()

    def _recorded_step(self) -> ActionExec | None:
        """One reasoning cycle, timing each stage for the cycle records."""
        clock = time.perf_counter_ns
        t0 = clock()
        self.cycle += 1
        self.sense()
        t1 = clock()
        self.deliberate()
        t2 = clock()
        action = self.act()
        self.recorder.record(self, t1 - t0, t2 - t1, clock() - t2, action)
        return action

    def idle(self) -> bool:
        """True when nothing can happen until something new arrives."""
        return not (self.events or self.running or self.feedback_queue or self._percepts_changed
                    or (self.waiting and self._due_waits()))

    def has_plan_for(self, op: str, kind: str, lit: Literal) -> bool:
        """True when some plan's trigger could be relevant to this event."""
        return (op, kind, lit.indicator) in self.plans

    # ---- deliberate -------------------------------------------------------------------------
    def deliberate(self) -> None:
        """Selects one event (FIFO) and adopts the first applicable plan for it."""
        self.selected_event = None
        if self.waiting:
            self._wake_waits()
        events = self.events
        # While contexts are tested nothing moves between intentions, so the list `.intend`
        # scans is built once (it changes only with the selected event's own intention).
        self._deliberating = True
        try:
            while events:
                ev = events.popleft()
                self.selected_event = ev
                if ev.intention is not None:
                    self._snapshot = None
                option = self.find_option(ev)
                if option is not None:
                    self.adopt(ev, *option)
                    return
                if ev.kind != "belief":
                    failure.no_applicable_plan(self, ev)
                    return
                if ev.intention is not None:
                    self.update_intention(ev.intention)
                    return
        finally:
            self._deliberating = False
            self._snapshot = None

    def find_option(self, ev: Event):
        """The first relevant plan (source order) whose context holds, with its bindings."""
        lit = ev.literal
        for plan, params, context in self.options(ev.key()):
            if params is not None:  # +g(X, Y): bind the parameters, nothing to unify
                s = dict(zip(params, lit.args, strict=False))  # same arity: in the key
            else:
                s = {}
                if not unify(plan.trigger.literal, lit, s):
                    continue
            if context is None:
                return plan, s
            try:
                s = context(s)
            except Exception as exc:  # e.g. 1/0 or a failing internal action in a context
                self.warn(f"context of plan {plan.name()} at {plan.loc} could not be evaluated "
                          f"for {ev}: {type(exc).__name__}: {exc}; plan not applicable")
                continue
            if s is not None:
                return plan, s
        return None

    def adopt(self, ev: Event, plan, s: dict) -> None:
        """Pushes the chosen plan: a new intention, or on top of the event's intention."""
        im = IntendedMeans(plan, ev.op, ev.kind, ev.literal, s, list(reversed(plan.body)))
        i = ev.intention
        if i is None:
            i = Intention()
            if ev.fail_base >= 0:
                im.fail_base = 0
        else:
            if ev.fail_base >= 0:
                im.fail_base = ev.fail_base
            else:
                self._tail_call(i, im)
        i.stack.append(im)
        self.running.append(i)

    def _tail_call(self, i: Intention, im: IntendedMeans) -> None:
        """Tail recursion: a caller whose last step posted the same goal leaves the stack."""
        top = i.stack[-1] if i.stack else None
        if top is None or not top.is_goal or len(top.steps) != 1 or top.fail_base >= 0:
            return
        if (top.op, top.kind, top.literal.functor, len(top.literal.args)) != (
                im.op, im.kind, im.literal.functor, len(im.literal.args)):
            return
        i.stack.pop()
        base = i.stack[-1] if i.stack else None
        if base is not None and base.ret:
            renaming = dict(top.ret or {})
            base.ret = {v: rename_free(t, top.s, renaming) for v, t in base.ret.items()}
        im.ret = None

    # ---- act --------------------------------------------------------------------------------
    def act(self) -> ActionExec | None:
        """Processes one action result, then runs one step of one intention (round-robin)."""
        self.action = None
        self.selected_intention = None
        if self.feedback_queue:
            self._process_feedback()
        if self.running:
            i = self.selected_intention = self.running.popleft()
            if body.execute(self, i):
                self.clear_intention(i)
        action = self.action
        if action is not None:
            self.pending_actions[action.intention.id] = action
        return action

    def _process_feedback(self) -> None:
        while self.feedback_queue:
            action, ok, reason = self.feedback_queue.popleft()
            i = action.intention
            if self.pending_actions.pop(i.id, None) is None:
                continue  # the intention was dropped meanwhile
            if ok:
                self.update_intention(i)
                self.clear_intention(i)
            else:
                message = reason or f"action {action} failed"
                failure.fail_intention(self, i, "action_failed", message)
            return

    def update_intention(self, i: Intention) -> None:
        """Consumes the current step and puts the intention back at the end of the queue."""
        if i.stack:
            steps = i.stack[-1].steps
            if steps:
                steps.pop()
            self.running.append(i)

    def clear_intention(self, i: Intention) -> None:
        """Pops finished plans, passing results back to their callers (Jason's ClrInt)."""
        while True:
            if not i.stack:
                self.drop_intention(i)
                return
            top = i.stack[-1]
            if top.steps:
                return
            i.stack.pop()
            if top.fail_base >= 0:
                del i.stack[top.fail_base:]
                if not i.stack:
                    continue
                caller = i.stack[-1]
                caller.ret = None
                if caller.steps:
                    caller.steps.pop()
                continue
            if not i.stack:
                continue
            caller = i.stack[-1]
            if caller.ret:
                body.return_values(caller, top)
            if caller.steps:
                caller.steps.pop()

    def warn(self, message: str) -> None:
        """Records and logs a warning (a dropped intention, a failed plan)."""
        self.warnings.append(message)
        log.warning("[%s] %s", self.name, message)

    def call_ia_in_context(self, call, s: dict):
        """Solutions of an internal action used in a context or rule body."""
        fn = self.internal_actions[call.name]
        fns = self.functions
        args = tuple([resolve(a, s, fns) for a in call.args])
        result = fn(self, args, s, None)
        if result is True:
            yield s
        elif result:
            yield from result
