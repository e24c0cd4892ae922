"""Logical consequence: solving contexts, rule bodies and test goals against the beliefs.

`solve(formula, s, agent)` is a generator of substitutions, in Jason's order: beliefs of a
predicate front first, rules expanded depth-first where they stand, `&` left to right, `|`
left then right, `not f` true when `f` has no solution.
"""

from __future__ import annotations

from .ast import And, IACall, Not, Or, Rel, Rule
from .expr import Arith, EvalError, Func
from .terms import ListTerm, Literal, Var, atom, deref, term_key
from .unify import _rename, rename_free, resolve, unify


def solve(f, s: dict, agent):
    """Yields every substitution extending `s` under which `f` holds."""
    tf = type(f)
    if tf is Literal:
        yield from _solve_literal(f, s, agent)
    elif tf is And:
        for s1 in solve(f.left, s, agent):
            yield from solve(f.right, s1, agent)
    elif tf is Not:
        for _ in solve(f.arg, s, agent):
            return
        yield s
    elif tf is Rel:
        yield from _solve_rel(f, s, agent)
    elif tf is IACall:
        yield from agent.call_ia_in_context(f, s)
    elif tf is Or:
        yield from solve(f.left, s, agent)
        yield from solve(f.right, s, agent)
    elif tf is Var:
        bound = deref(f, s)
        if isinstance(bound, Var):
            raise EvalError(f"unbound variable {f.name} used as a formula")
        yield from solve(bound, s, agent)
    else:
        raise EvalError(f"{f!r} is not a formula")


def first_solution(f, s: dict, agent) -> dict | None:
    """The first substitution under which `f` holds, or None."""
    for s1 in solve(f, s, agent):
        return s1
    return None


def _solve_literal(q: Literal, s: dict, agent):
    """An iterator over the solutions of a belief query (facts and rules, Jason's order)."""
    if not q.args and not q.annots and not q.neg:
        if q.functor == "true":
            return iter((s,))
        if q.functor == "false":
            return iter(())
    cache = agent.rule_cache
    if q.indicator in cache.deps:
        key, free = cache.key(q, s)
        if key is not None:
            return _cached(q, s, agent, key, free)
    return _solve_uncached(q, s, agent)


def _solve_uncached(q: Literal, s: dict, agent):
    plain = q.ground and not q.annots
    for b in agent.beliefs.candidates(q.indicator):
        if type(b) is Rule:
            yield from _solve_rule(q, b, s, agent)
            continue
        if plain:
            if b.key() == q.key():
                yield s
            continue
        s1 = dict(s)
        if unify(q, b, s1):
            yield s1


def _cached(q: Literal, s: dict, agent, key, free: list):
    cache = agent.rule_cache
    rows = cache.lookup(key)
    if rows is None:
        solutions = list(_solve_uncached(q, s, agent))
        cache.store(key, free, solutions)
        rows = cache.answers.get(key)
        if rows is None:
            yield from solutions
            return
    for row in rows:
        s1 = dict(s)
        for v, value in zip(free, row, strict=True):
            s1[v] = value
        yield s1


def _solve_rule(q: Literal, rule: Rule, s: dict, agent):
    """Solves a rule in a frame of its own, instead of copying it with fresh variables.

    The query's arguments are resolved and their unbound variables replaced by fresh ones, so
    no variable of the caller (possibly this very rule, one level up) meets the rule's own.
    Each solution maps the fresh variables' values back into the caller's substitution.
    """
    renaming: dict = {}
    args = [rename_free(a, s, renaming) for a in q.args]
    frame: dict = {}
    for h, a in zip(rule.head.args, args, strict=True):
        if not unify(h, a, frame):
            return
    for solution in agent.rule_body(rule)(frame):
        s1 = dict(s)
        fresh: dict = {}
        for var, stand_in in renaming.items():
            value = resolve(stand_in, solution)
            if value is not stand_in:
                s1[var] = _rename(value, fresh)
        yield s1


def _solve_rel(f: Rel, s: dict, agent):
    fns = agent.functions
    left = resolve(f.left, s, fns)
    right = resolve(f.right, s, fns)
    op = f.op
    if op == "=":
        s1 = dict(s)
        if unify(left, right, s1):
            yield s1
        return
    if op == "=..":
        yield from _univ(left, right, s)
        return
    if compare(op, left, right):
        yield s


def compare(op: str, a, b) -> bool:
    """Evaluates a relational operator on resolved terms."""
    if op == "==":
        return same_term(a, b)
    if op == "\\==":
        return not same_term(a, b)
    if type(a) is float and type(b) is float:
        if op == "<":
            return a < b
        if op == ">":
            return a > b
        if op == "<=":
            return a <= b
        return a >= b
    if isinstance(a, (Var, Arith, Func)) or isinstance(b, (Var, Arith, Func)):
        raise EvalError(f"cannot compare {a!r} {op} {b!r}: unbound variables")
    ka, kb = order_key(a), order_key(b)
    return {"<": ka < kb, ">": ka > kb, "<=": ka <= kb, ">=": ka >= kb}[op]


def same_term(a, b) -> bool:
    """Structural identity (`==`): numbers by value, literals with their annotations."""
    if isinstance(a, Var) or isinstance(b, Var):
        return a is b
    if type(a) is not type(b):
        return False
    if isinstance(a, Literal):
        return a == b
    if isinstance(a, ListTerm):
        return len(a.items) == len(b.items) and all(map(same_term, a.items, b.items)) and (
            same_term(a.tail, b.tail) if a.tail is not None or b.tail is not None else True
        )
    return a == b


def order_key(t):
    """The standard order of terms: numbers < atoms < strings < structures < lists."""
    if type(t) is float:
        return (0, t)
    if isinstance(t, Literal):
        if not t.args:
            return (1, t.functor)
        return (3, len(t.args), t.functor, tuple(order_key(a) for a in t.args))
    if isinstance(t, str):
        return (2, t)
    if isinstance(t, ListTerm):
        return (4, tuple(order_key(a) for a in t.items))
    return (5, term_key(t))


def _univ(left, right, s: dict):
    s1 = dict(s)
    if isinstance(left, Literal):
        parts = ListTerm((atom(left.functor), ListTerm(left.args), ListTerm(left.annots)))
        if unify(parts, right, s1):
            yield s1
        return
    if isinstance(right, ListTerm) and right.items:
        functor = deref(right.items[0], s)
        args = right.items[1].items if len(right.items) > 1 else ()
        if unify(left, Literal(functor.functor, tuple(args)), s1):
            yield s1
