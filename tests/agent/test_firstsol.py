"""The compiled evaluators against `logic.solve`: same first solution, same solutions.

`firstsol.compile_first` (plan contexts) and `firstsol.compile_solutions` (rule bodies) are
fast paths of `logic.solve`. Here every context and every rule body of the self-checking
program and the conformance programs is evaluated both ways in every state the programs reach.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from agent.firstsol import compile_first
from agent.logic import solve
from agent.parser import parse
from agent.replay import load_agent, replay
from agent.runtime import Agent
from agent.terms import Literal, fresh_var
from agent.unify import resolve

PROGRAMS = Path(__file__).parent / "programs"
TRACES = [("bench", "bench-seed42"), ("hermes", "hermes-seed1"), ("features", "features-seed5")]


def _bindings(s):
    """A substitution as text, each variable resolved (None when there is no solution)."""
    if s is None:
        return None
    return {v.name: str(resolve(v, s)) for v in s}


def _outcome(solutions):
    """The solutions a call gives, as text, or the error it raises."""
    try:
        return [_bindings(s) for s in solutions()]
    except Exception as exc:  # e.g. comparing an unbound variable: both must raise it
        return type(exc).__name__


class Differential:
    """Evaluates each context and rule body the agent uses both ways; the compiled answer is
    the one the agent goes on with."""

    def __init__(self, agent):
        self.agent, self.differ = agent, []
        self.contexts, self.rules = set(), set()
        self._checking = False  # while both ways run, nested rules are not checked again
        agent.rule_cache.deps.clear()  # no memoised answers: every rule query runs its body
        self._context_of, self._rule_body = agent.context_of, agent.rule_body
        agent.context_of, agent.rule_body = self.context_of, self.rule_body

    def context_of(self, plan):
        compiled = self._context_of(plan)

        def checked(s):
            self.contexts.add(plan.index)
            self._compare(plan.context, s, lambda: [compiled(s)],
                          lambda: [next(solve(plan.context, s, self.agent), None)])
            return compiled(s)

        return checked

    def rule_body(self, rule):
        compiled = self._rule_body(rule)
        if self._checking:
            return compiled
        first = compile_first(rule.body, self.agent)

        def checked(frame):
            self.rules.add(id(rule))
            body = rule.body
            self._compare(body, frame, lambda: compiled(frame), lambda: solve(body, frame, agent))
            self._compare(body, frame, lambda: [first(frame)],
                          lambda: [next(solve(body, frame, agent), None)])
            return compiled(frame)

        agent = self.agent
        return checked

    def query_unused_rules(self) -> None:
        """Queries, with free arguments, each rule the run never reached."""
        for rule in self.agent.program.rules:
            if id(rule) not in self.rules:
                head = rule.head
                query = Literal(head.functor, tuple(fresh_var() for _ in head.args))
                _outcome(lambda q=query: solve(q, {}, self.agent))

    def assert_alike_everywhere(self) -> None:
        """Both ways agreed, on every context and every rule body of the program."""
        self.query_unused_rules()
        assert self.differ == []
        plans, rules = self.agent.program.plans, self.agent.program.rules
        assert self.contexts == {p.index for p in plans if p.context is not None}
        assert self.rules == {id(r) for r in rules}

    def _compare(self, formula, s, ours, reference):
        self._checking = True
        try:
            ours, reference = _outcome(ours), _outcome(reference)
        finally:
            self._checking = False
        if ours != reference:
            self.differ.append((str(formula), _bindings(s), ours, reference))


def test_selfcheck_program_compiled_and_solved_alike():
    agent = Agent(parse((PROGRAMS / "selfcheck.asl").read_text(), "selfcheck.asl"),
                  output=lambda text: None, clock=lambda: 0.0)
    check = Differential(agent)
    for _ in range(2000):
        action = agent.step()
        if action is not None:
            agent.feedback(action, True)
            if str(action) == "done":
                break
    check.assert_alike_everywhere()


@pytest.mark.parametrize(("program", "script"), TRACES)
def test_conformance_program_compiled_and_solved_alike(shared, program, script):
    conf = shared / "conformance"
    agent = load_agent(conf / f"{program}.asl", output=lambda text: None)
    check = Differential(agent)
    with open(conf / f"{script}.percepts") as lines:
        for _ in replay(agent, lines):
            pass
    check.assert_alike_everywhere()
