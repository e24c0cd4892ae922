"""Events, intended means, intentions and pending actions: the agent's circumstance."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

from .ast import Plan, Trigger
from .terms import Literal, Var, term_str

SUSPEND = "suspend"  # an internal action's answer: the intention left the queue (.wait, drops)

_intention_ids = itertools.count(1)
_action_ids = itertools.count(1)


@dataclass(slots=True, eq=False)
class Event:
    """A triggering event; `intention` is None for external events (a new focus)."""

    op: str  # '+' or '-'
    kind: str  # belief | achieve | test
    literal: Literal
    intention: Intention | None = None
    fail_base: int = -1  # for -!g events: stack depth of the goal that failed

    def key(self) -> tuple:
        """The index key of plans relevant to this event."""
        return (self.op, self.kind, self.literal.indicator)

    def __str__(self) -> str:
        return str(Trigger(self.op, self.kind, self.literal))


@dataclass(slots=True, eq=False)
class IntendedMeans:
    """A plan instance on an intention's stack: its bindings and the steps left to run."""

    plan: Plan
    op: str
    kind: str
    literal: Literal  # the event literal the plan was chosen for
    s: dict  # the substitution of this plan instance
    steps: list  # steps left, the current one last (so pop() consumes it)
    ret: dict | None = None  # while a sub-goal runs: caller var -> term in the callee's scope
    fail_base: int = -1  # for a failure-handling plan: depth of the goal it handles

    @property
    def is_goal(self) -> bool:
        return self.kind != "belief"

    @property
    def is_goal_addition(self) -> bool:
        return self.op == "+" and self.kind != "belief"

    def current(self):
        """The step about to run, or None when the plan is finished."""
        return self.steps[-1] if self.steps else None

    def describe(self) -> str:
        """The trigger and where the plan was written."""
        trigger = Trigger(self.op, self.kind, self.literal)
        return f"{trigger} (plan {self.plan.name()} at {self.plan.loc})"


@dataclass(slots=True, eq=False)
class Intention:
    """A stack of intended means, the newest last."""

    stack: list = field(default_factory=list)
    id: int = field(default_factory=lambda: next(_intention_ids))

    @property
    def top(self) -> IntendedMeans:
        return self.stack[-1]

    def finished(self) -> bool:
        return not self.stack

    def intends(self, goal: Literal, s: dict, unify) -> dict | None:
        """The substitution under which some adopted goal `+!g` unifies with `goal`."""
        if _only_anonymous(goal):  # .intend(g(_, _)): functor and arity decide
            for im in self.stack:
                lit = im.literal
                if (im.op == "+" and im.kind == "achieve" and lit.functor == goal.functor
                        and len(lit.args) == len(goal.args) and not lit.neg):
                    return s
            return None
        for im in reversed(self.stack):
            if im.op == "+" and im.kind == "achieve":
                s1 = dict(s)
                if unify(goal, im.literal, s1):
                    return s1
        return None

    def __str__(self) -> str:
        return " <- ".join(term_str(im.literal) for im in reversed(self.stack))


def _only_anonymous(goal) -> bool:
    """True for a goal pattern whose arguments are all distinct `_` (and no annotations)."""
    if not isinstance(goal, Literal) or goal.annots or goal.neg:
        return False
    seen = set()
    for a in goal.args:
        if type(a) is not Var or not a.anon or a in seen:
            return False
        seen.add(a)
    return True


@dataclass(slots=True, eq=False)
class ActionExec:
    """An environment action sent to the host, waiting for its result."""

    term: Literal
    intention: Intention
    id: int = field(default_factory=lambda: next(_action_ids))

    def __str__(self) -> str:
        return term_str(self.term)
