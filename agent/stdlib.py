"""The internal actions (`.print`, `.intend`, `.findall`, ...), keyed by name.

An internal action is `fn(agent, args, s, ctx)`: `args` are resolved under `s`; `ctx` is
`(intention, intended_means, step)` in a plan body and None in a context. It answers True
(succeeded), False (failed), SUSPEND (the intention left the queue), or an iterable of
substitutions extending `s` (the first is taken in a body; all are tried in a context).
A host extends the table with `Agent(..., internal_actions={"name": fn})`.
"""

from __future__ import annotations

from .ast import IACall, Program, Step
from .expr import EvalError
from .intentions import SUSPEND, Intention
from .logic import solve
from .stdlib_goals import GOAL_ACTIONS
from .terms import ListTerm, Literal, Var, plain_str, term_str
from .unify import resolve, unify


def _unify_out(term, value, s: dict):
    s1 = dict(s)
    return [s1] if unify(term, value, s1) else []


def _print(agent, args, s, ctx):
    agent.output("".join(plain_str(a) for a in args))
    return True


def _findall(agent, args, s, ctx):
    template, query, out = args
    results = tuple(resolve(template, s1, agent.functions) for s1 in solve(query, s, agent))
    return _unify_out(out, ListTerm(results), s)


def _count(agent, args, s, ctx):
    query, out = args
    n = sum(1 for _ in solve(query, s, agent))
    return _unify_out(out, float(n), s)


def _length(agent, args, s, ctx):
    seq, out = args
    if isinstance(seq, ListTerm):
        return _unify_out(out, float(len(seq.items)), s)
    if isinstance(seq, str):
        return _unify_out(out, float(len(seq)), s)
    return False


def _member(agent, args, s, ctx):
    item, seq = args
    if not isinstance(seq, ListTerm):
        return False
    return _member_solutions(item, seq, s)


def _member_solutions(item, seq, s):
    for x in seq.items:
        s1 = dict(s)
        if unify(item, x, s1):
            yield s1


def _nth(agent, args, s, ctx):
    index, seq, item = args
    if not isinstance(seq, ListTerm):
        raise EvalError(f".nth: {term_str(seq)} is not a list")
    if isinstance(index, Var):
        return _nth_solutions(index, seq, item, s)
    n = int(index)
    if not 0 <= n < len(seq.items):
        raise EvalError(f".nth: index {n} out of range for a list of {len(seq.items)}")
    return _unify_out(item, seq.items[n], s)


def _nth_solutions(index, seq, item, s):
    for n, x in enumerate(seq.items):
        s1 = dict(s)
        if unify(item, x, s1) and unify(index, float(n), s1):
            yield s1


def _concat(agent, args, s, ctx):
    *parts, out = args
    if parts and isinstance(parts[0], ListTerm):
        items: tuple = ()
        for p in parts:
            if not isinstance(p, ListTerm):
                raise EvalError(f".concat: {term_str(p)} is not a list")
            items += p.items
        return _unify_out(out, ListTerm(items), s)
    return _unify_out(out, "".join(plain_str(p) for p in parts), s)


def _range(agent, args, s, ctx):
    var, start, end, *rest = args
    step = int(rest[0]) if rest else 1
    lo, hi = int(start), int(end)
    if not isinstance(var, Var):
        return lo <= int(var) <= hi
    return _range_solutions(var, lo, hi, step, s)


def _range_solutions(var, lo, hi, step, s):
    v = lo
    while (v <= hi) if step > 0 else (v >= hi):
        s1 = dict(s)
        s1[var] = float(v)
        yield s1
        v += step


def _my_name(agent, args, s, ctx):
    from .terms import atom

    return _unify_out(args[0], atom(agent.name), s)


def _abolish(agent, args, s, ctx):
    pattern = args[0]
    if not isinstance(pattern, Literal):
        return False
    agent.beliefs.abolish(pattern.indicator, lambda b: unify(pattern, b, dict(s)))
    return True


def _wait(agent, args, s, ctx):
    if ctx is None or not args or type(args[0]) is not float:
        raise EvalError(".wait needs a number of milliseconds, in a plan body")
    i: Intention = ctx[0]
    agent.waiting[i.id] = (agent.clock() + args[0] / 1000.0, i)
    return SUSPEND


def _fail(agent, args, s, ctx):
    return False


STDLIB = {
    "print": _print,
    "println": _print,
    "findall": _findall,
    "count": _count,
    "length": _length,
    "member": _member,
    "nth": _nth,
    "concat": _concat,
    "range": _range,
    "my_name": _my_name,
    "abolish": _abolish,
    "wait": _wait,
    "fail": _fail,
}
STDLIB.update(GOAL_ACTIONS)


class UnknownInternalAction(Exception):
    """A program calls an internal action that no table provides."""


def check_internal_actions(program: Program, table: dict) -> None:
    """Raises UnknownInternalAction naming file:line:col for the first unknown `.name`."""
    for plan in program.plans:
        for call in _calls(plan.context):
            _check(call, table)
        for step in plan.body:
            for call in _step_calls(step):
                _check(call, table)
    for rule in program.rules:
        for call in _calls(rule.body):
            _check(call, table)


def _check(call: IACall, table: dict) -> None:
    if call.name not in table:
        raise UnknownInternalAction(f"{call.loc}: unknown internal action .{call.name}")


def _step_calls(step: Step):
    if step.kind == "ia":
        yield step.term
    yield from _calls(step.term)
    for cond, block in step.branches:
        yield from _calls(cond)
        for inner in block:
            yield from _step_calls(inner)
    for inner in step.orelse:
        yield from _step_calls(inner)


def _calls(f):
    if isinstance(f, IACall):
        yield f
        for a in f.args:
            yield from _calls(a)
    elif isinstance(f, Literal):
        for a in f.args:
            yield from _calls(a)
    elif hasattr(f, "left"):
        yield from _calls(f.left)
        yield from _calls(f.right)
    elif hasattr(f, "arg"):
        yield from _calls(f.arg)
