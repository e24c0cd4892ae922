"""Memoised rule queries: a rule's answers are reused while the beliefs it reads are unchanged.

Only rules that are pure functions of the belief base qualify: no recursion, no internal
actions, no `math.random`, no variable used as a formula. For those, a query's complete list of
answers (in Jason's order) is computed once and replayed while the version of every predicate
the rule reads, directly or through other rules, is the same. This keeps the semantics (same
answers, same order, same count) and removes most of the cost of rules evaluated every cycle.
"""

from __future__ import annotations

from .ast import And, IACall, Not, Or, Rel, Rule
from .expr import Arith, Func
from .terms import ListTerm, Literal, Var, deref, is_ground


def _literals(f, out: list) -> bool:
    """Collects the belief literals a formula reads; False if it is not cacheable."""
    tf = type(f)
    if tf is Literal:
        out.append(f.indicator)
        return all(_pure_term(a) for a in f.args)
    if tf is And or tf is Or:
        return _literals(f.left, out) and _literals(f.right, out)
    if tf is Not:
        return _literals(f.arg, out)
    if tf is Rel:
        return _pure_term(f.left) and _pure_term(f.right)
    return False  # internal actions, variables as formulas


def _pure_term(t) -> bool:
    if isinstance(t, Func):
        return t.name != "math.random" and all(_pure_term(a) for a in t.args)
    if isinstance(t, Arith):
        return _pure_term(t.left) and (t.right is None or _pure_term(t.right))
    if isinstance(t, Literal):
        return all(_pure_term(a) for a in t.args)
    if isinstance(t, ListTerm):
        return all(_pure_term(a) for a in t.items)
    return not isinstance(t, IACall)


def cacheable_dependencies(rules: list[Rule]) -> dict[tuple, tuple]:
    """For each cacheable rule predicate, the predicates its answers depend on."""
    direct: dict[tuple, set] = {}
    pure: dict[tuple, bool] = {}
    for rule in rules:
        ind = rule.head.indicator
        reads: list = []
        ok = _literals(rule.body, reads)
        direct.setdefault(ind, set()).update(reads)
        pure[ind] = pure.get(ind, True) and ok
    deps = {}
    for ind in direct:
        closure = _closure(ind, direct, pure)
        if closure is not None:
            deps[ind] = tuple(sorted(closure | {ind}, key=repr))
    return deps


def _closure(start: tuple, direct: dict, pure: dict):
    seen, stack = set(), [start]
    while stack:
        ind = stack.pop()
        if not pure.get(ind, True):
            return None
        for d in direct.get(ind, ()):
            if d == start:
                return None  # recursive
            if d not in seen:
                seen.add(d)
                stack.append(d)
    return seen


class RuleCache:
    """Answers of cacheable rule queries, keyed by the query's shape and the beliefs' epoch."""

    # A predicate whose queries rarely repeat (arguments that vary continuously, like a
    # distance) is not worth caching: after TRIAL lookups with fewer than half hits, it is
    # solved directly. The decision depends only on the agent's own history (deterministic).
    TRIAL = 64

    def __init__(self, deps: dict[tuple, tuple], beliefs):
        self.deps = dict(deps)
        self.epochs = beliefs.epochs
        dependents: dict[tuple, list] = {}
        for rule, reads in deps.items():
            for ind in reads:
                dependents.setdefault(ind, []).append(rule)
        beliefs.dependents.update({ind: tuple(rules) for ind, rules in dependents.items()})
        self.answers: dict = {}
        self._stats: dict[tuple, list] = {}  # indicator -> [lookups, hits]

    def _count(self, indicator: tuple, hit: bool) -> None:
        st = self._stats.setdefault(indicator, [0, 0])
        st[0] += 1
        st[1] += hit
        if st[0] >= self.TRIAL:
            if st[1] * 2 < st[0]:
                self.deps.pop(indicator, None)  # stop caching this predicate
            st[0] = st[1] = 0

    def key(self, q: Literal, s: dict):
        """The cache key of a query and its unbound variables, or None if not cacheable."""
        deps = self.deps.get(q.indicator)
        if deps is None or q.annots:
            return None, None
        free: list = []
        shape = tuple(_shape(a, s, free) for a in q.args)
        if shape is None or None in shape:
            return None, None
        return (q.indicator, shape, self.epochs.get(q.indicator, 0)), free

    def lookup(self, key):
        """The stored answers (a list of rows) or None; counts hits per predicate."""
        rows = self.answers.get(key)
        self._count(key[0], rows is not None)
        return rows

    def store(self, key, free: list, solutions: list) -> None:
        """Stores the values each solution gives the free variables (if they are all ground)."""
        rows = []
        for s1 in solutions:
            row = tuple(_value(v, s1) for v in free)
            if not all(is_ground(x) for x in row):
                return
            rows.append(row)
        if len(self.answers) > 128:
            self.answers.clear()
        self.answers[key] = rows


def _shape(t, s: dict, free: list):
    t = deref(t, s)
    if isinstance(t, Var):
        for k, v in enumerate(free):
            if v is t:
                return ("$", k)
        free.append(t)
        return ("$", len(free) - 1)
    if type(t) is float or type(t) is str:
        return t
    if isinstance(t, Literal) and t.ground:
        return t.key()
    if isinstance(t, ListTerm) and t.ground:
        return ("[", tuple(_shape(a, s, free) for a in t.items))
    return None


def _value(v: Var, s: dict):
    from .unify import resolve

    return resolve(v, s)
