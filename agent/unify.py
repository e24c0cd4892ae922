"""Unification and substitution over AgentSpeak terms.

A substitution is a dict `{Var: term}`. `unify(a, b, s)` extends `s` in place and returns
True, or returns False leaving `s` partly extended (callers unify into a copy when they need
to backtrack). Annotations follow Jason: the annotations of the first literal must be a
subset of those of the second (a plan's trigger against an event, a query against a belief).
"""

from __future__ import annotations

from .expr import BINARY, FUNCTIONS, Arith, EvalError, Func, number
from .terms import EMPTY_LIST, ListTerm, Literal, Var, fresh_var


def unify(a, b, s: dict) -> bool:
    """Unifies `a` with `b` under `s`, extending `s`."""
    ta = type(a)
    while ta is Var:
        v = s.get(a)
        if v is None:
            break
        a = v
        ta = type(a)
    tb = type(b)
    while tb is Var:
        v = s.get(b)
        if v is None:
            break
        b = v
        tb = type(b)
    if a is b:
        return True
    if ta is Var:
        s[a] = b
        return True
    if tb is Var:
        s[b] = a
        return True
    if ta is not tb:
        return False
    if ta is Literal:
        return _unify_literal(a, b, s)
    if ta is ListTerm:
        return _unify_list(a, b, s)
    return a == b


def _unify_literal(a: Literal, b: Literal, s: dict) -> bool:
    if a.functor != b.functor or a.neg != b.neg or len(a.args) != len(b.args):
        return False
    if a.ground and b.ground and not a.annots:
        return a.key() == b.key()
    for x, y in zip(a.args, b.args, strict=True):
        if not unify(x, y, s):
            return False
    return not a.annots or unify_annots(a.annots, b.annots, s)


def unify_annots(pattern: tuple, target: tuple, s: dict) -> bool:
    """Each annotation of `pattern` must unify with some annotation of `target`."""
    for p in pattern:
        for t in target:
            trial = dict(s)
            if unify(p, t, trial):
                s.update(trial)
                break
        else:
            return False
    return True


def _unify_list(a: ListTerm, b: ListTerm, s: dict) -> bool:
    ai, bi = a.items, b.items
    if not ai or not bi:
        if not ai and not bi:
            if a.tail is None and b.tail is None:
                return True
            return unify(a.tail or EMPTY_LIST, b.tail or EMPTY_LIST, s)
        empty, other = (a, b) if not ai else (b, a)
        return empty.tail is not None and unify(empty.tail, other, s)
    n = min(len(ai), len(bi))
    for x, y in zip(ai[:n], bi[:n], strict=True):
        if not unify(x, y, s):
            return False
    rest_a = _rest(a, n)
    rest_b = _rest(b, n)
    if rest_a is EMPTY_LIST and rest_b is EMPTY_LIST:
        return True
    return unify(rest_a, rest_b, s)


def _rest(lst: ListTerm, n: int):
    """The list after its first n items: a ListTerm, the tail, or EMPTY_LIST."""
    if len(lst.items) > n:
        return ListTerm(lst.items[n:], lst.tail)
    return lst.tail if lst.tail is not None else EMPTY_LIST


def resolve(t, s: dict, fns: dict = FUNCTIONS):
    """Applies `s` to `t`, evaluating arithmetic whose operands are bound."""
    tt = type(t)
    while tt is Var:
        v = s.get(t)
        if v is None:
            return t
        t = v
        tt = type(t)
    if tt is float or tt is str:
        return t
    if tt is Literal:
        if t.ground:
            return t
        annots = t.annots
        return Literal(
            t.functor,
            tuple([resolve(a, s, fns) for a in t.args]),
            tuple([resolve(a, s, fns) for a in annots]) if annots else (),
            t.neg,
        )
    if tt is ListTerm:
        if t.ground:
            return t
        tail = None if t.tail is None else resolve(t.tail, s, fns)
        return ListTerm(tuple([resolve(a, s, fns) for a in t.items]), tail)
    if tt is Arith:
        return _eval_arith(t, s, fns)
    if tt is Func:
        return _eval_func(t, s, fns)
    return t


def _eval_arith(t: Arith, s: dict, fns: dict):
    left = resolve(t.left, s, fns)
    if t.op == "neg":
        if type(left) is float:
            return -left
        return Arith("neg", left)
    right = resolve(t.right, s, fns)
    if type(left) is float and type(right) is float:
        return BINARY[t.op](left, right)
    if isinstance(left, Var) or isinstance(right, Var):
        return Arith(t.op, left, right)
    raise EvalError(f"{left!r} {t.op} {right!r}: not numbers")


def _eval_func(t: Func, s: dict, fns: dict):
    args = tuple([resolve(a, s, fns) for a in t.args])
    entry = fns.get(t.name)
    if entry is None:
        raise EvalError(f"unknown function {t.name}/{len(args)}")
    arity, fn = entry
    if arity is not None and arity != len(args):
        raise EvalError(f"{t.name} takes {arity} arguments, got {len(args)}")
    if any(isinstance(a, Var) for a in args):
        return Func(t.name, args)
    return float(fn(*[number(a, t) for a in args]))


def rename_free(t, s: dict, renaming: dict, fns: dict = FUNCTIONS):
    """Resolves `t` and replaces its unbound variables by fresh ones, recorded in `renaming`."""
    t = resolve(t, s, fns)
    return _rename(t, renaming)


def _rename(t, renaming: dict):
    if isinstance(t, Var):
        v = renaming.get(t)
        if v is None:
            v = renaming[t] = fresh_var()
        return v
    tt = type(t)
    if tt is Literal and not t.ground:
        return Literal(
            t.functor,
            tuple([_rename(a, renaming) for a in t.args]),
            tuple([_rename(a, renaming) for a in t.annots]),
            t.neg,
        )
    if tt is ListTerm and not t.ground:
        tail = None if t.tail is None else _rename(t.tail, renaming)
        return ListTerm(tuple([_rename(a, renaming) for a in t.items]), tail)
    if tt is Arith and not t.ground:
        right = None if t.right is None else _rename(t.right, renaming)
        return Arith(t.op, _rename(t.left, renaming), right)
    if tt is Func and not t.ground:
        return Func(t.name, tuple([_rename(a, renaming) for a in t.args]))
    return t
