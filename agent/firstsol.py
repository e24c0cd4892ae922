"""Formulas compiled for their first solution: plan contexts, conditions, test goals.

Choosing a plan needs only the first solution of its context, in Jason's order. `compile_first`
turns a formula into a closure `first(s) -> dict | None` that avoids the generator machinery of
`logic.solve` wherever a part cannot offer a second, different solution: `not`, relational
tests, internal actions used as tests, and ground queries of predicates without rules. Parts that
can backtrack (queries that bind variables, rules, `|`) still enumerate their solutions with
`solve`, so the answer is exactly `next(solve(f, s), None)`.
"""

from __future__ import annotations

from .ast import And, IACall, Not, Or, Rel
from .intentions import _only_anonymous
from .logic import _solve_literal, _solve_rel, compare, solve
from .stdlib import STDLIB
from .terms import Literal, Var
from .unify import resolve, unify


def _conjuncts(f, out: list) -> list:
    if type(f) is And:
        _conjuncts(f.left, out)
        _conjuncts(f.right, out)
    else:
        out.append(f)
    return out


def compile_first(f, agent):
    """A closure giving the first solution of `f` (or None), as `solve` would."""
    if type(f) is And:
        return _compile_and(_conjuncts(f, []), agent)
    test = _compile_test(f, agent)
    if test is not None:
        return test
    if type(f) is Or:
        left, right = compile_first(f.left, agent), compile_first(f.right, agent)

        def first_or(s):
            r = left(s)
            return r if r is not None else right(s)

        return first_or
    return lambda s: next(solve(f, s, agent), None)


def _compile_test(f, agent):
    """A closure for a part with at most one distinct solution, or None if it can backtrack."""
    tf = type(f)
    if tf is Not:
        inner = compile_first(f.arg, agent)
        return lambda s: s if inner(s) is None else None
    if tf is Rel:
        return _compile_rel(f, agent)
    if tf is IACall and not any(_has_named_var(a) for a in f.args):
        return _compile_ia(f, agent)
    if tf is Literal and f.ground and not f.annots:
        return _compile_ground_query(f, agent)
    return None


def _has_named_var(t) -> bool:
    if type(t) is Var:
        return not t.anon
    if type(t) is Literal:
        return not t.ground and (any(map(_has_named_var, t.args))
                                 or any(map(_has_named_var, t.annots)))
    items = getattr(t, "items", None)
    if items is not None:
        return any(map(_has_named_var, items)) or (t.tail is not None and _has_named_var(t.tail))
    return any(_has_named_var(getattr(t, a)) for a in ("left", "right", "args") if hasattr(t, a))


def _compile_intend(goal, agent):
    """`.intend(g)` with nothing to bind: true when some intention has adopted `g`."""

    if not _only_anonymous(goal):
        def first_intend(s):
            for i in agent.intention_list():
                if i.intends(goal, s, unify) is not None:
                    return s
            return None

        return first_intend
    functor, arity = goal.functor, len(goal.args)

    def first_intend_functor(s):
        for i in agent.intention_list():
            for im in i.stack:
                lit = im.literal
                if (lit.functor == functor and im.kind == "achieve" and im.op == "+"
                        and len(lit.args) == arity and not lit.neg):
                    return s
        return None

    return first_intend_functor


def _is_value(t) -> bool:
    """True for a term that resolving cannot change (no expressions, no named variables)."""
    if type(t) is Var:
        return t.anon
    if type(t) is Literal:
        return all(_is_value(a) for a in t.args) and all(_is_value(a) for a in t.annots)
    return type(t) is float or type(t) is str


def _compile_rel(f: Rel, agent):
    fns = agent.functions
    if f.op == "=":
        left, right = f.left, f.right

        def first_unify(s):
            s1 = dict(s)
            return s1 if unify(resolve(left, s, fns), resolve(right, s, fns), s1) else None

        return first_unify
    if f.op == "=..":
        return lambda s: next(_solve_rel(f, s, agent), None)
    op, left, right = f.op, f.left, f.right
    return lambda s: s if compare(op, resolve(left, s, fns), resolve(right, s, fns)) else None


def _compile_ia(call: IACall, agent):
    if call.name == "intend" and len(call.args) == 1 and _is_value(call.args[0]) \
            and agent.internal_actions["intend"] is STDLIB["intend"]:
        return _compile_intend(call.args[0], agent)
    fn = agent.internal_actions[call.name]
    args = call.args
    fns = agent.functions
    static = all(_is_value(a) for a in args)  # nothing to resolve: values and `_` only

    def first_ia(s):
        values = args if static else tuple([resolve(a, s, fns) for a in args])
        result = fn(agent, values, s, None)
        if result is True:
            return s
        if not result:
            return None
        for s1 in result:
            return s1
        return None

    return first_ia


def _compile_ground_query(q: Literal, agent):
    if q.functor == "true" and not q.args and not q.neg:
        return lambda s: s
    if q.functor == "false" and not q.args and not q.neg:
        return lambda s: None
    if q.indicator in agent.rule_indicators:
        return lambda s: next(_solve_literal(q, s, agent), None)
    key, ind, bb = q.key(), q.indicator, agent.beliefs

    def first_fact(s):
        for b in bb.candidates(ind):
            k = b._key
            if (k if k is not None else b.key()) == key:
                return s
        return None

    return first_fact


def _compile_and(parts: list, agent):
    steps = []
    for p in parts:
        test = _compile_test(p, agent)
        steps.append((True, test) if test is not None else (False, p))
    n = len(steps)

    def first_from(s, i):
        while i < n:
            det, part = steps[i]
            if det:
                s = part(s)
                if s is None:
                    return None
                i += 1
                continue
            for s1 in _iterate(part, s, agent):
                r = first_from(s1, i + 1)
                if r is not None:
                    return r
            return None
        return s

    return lambda s: first_from(s, 0)


def _iterate(part, s, agent):
    if type(part) is Literal:
        return _solve_literal(part, s, agent)
    return solve(part, s, agent)


def compile_solutions(f, agent):
    """A generator function giving every solution of `f`, exactly as `solve` (rule bodies).

    Conjunctions are flattened; `not`, relational tests and ground fact queries (which have at
    most one solution) are checked inline; queries of plain facts iterate the facts directly.
    """
    parts = _conjuncts(f, []) if type(f) is And else [f]
    steps = []
    for p in parts:
        test = None if type(p) is IACall else _compile_test(p, agent)
        steps.append((True, test) if test is not None else (False, _iterator(p, agent)))
    n = len(steps)

    def solutions_from(s, i):
        while i < n:
            det, part = steps[i]
            if not det:
                for s1 in part(s):
                    yield from solutions_from(s1, i + 1)
                return
            s = part(s)
            if s is None:
                return
            i += 1
        yield s

    return lambda s: solutions_from(s, 0)


def _iterator(p, agent):
    """The solutions of one conjunct, as a function of the substitution."""
    if type(p) is Literal and not p.annots and p.indicator not in agent.rule_indicators:
        bb, ind = agent.beliefs, p.indicator

        def facts(s):
            for b in bb.candidates(ind):
                s1 = dict(s)
                if unify(p, b, s1):
                    yield s1

        return facts
    if type(p) is Literal:
        return lambda s: _solve_literal(p, s, agent)
    return lambda s: solve(p, s, agent)
