"""The agent's compiled program parts: plan contexts, rule bodies, plain trigger parameters.

Each is built on first use and kept per agent (the closures capture the agent's beliefs and
internal actions), so a plan's context is analysed once, not at every reasoning cycle.
"""

from __future__ import annotations

from .firstsol import compile_first, compile_solutions
from .terms import Var


class CompiledParts:
    """Caches of compiled contexts, rule bodies and trigger parameters (mixed into Agent)."""

    def _trigger_params(self, plan):
        """The trigger's variables when its arguments are distinct variables (else None)."""
        key = plan.index
        if key in self._params:
            return self._params[key]
        tl = plan.trigger.literal
        params = tuple(tl.args)
        ok = (not tl.annots and all(type(a) is Var and not a.anon for a in params)
              and len(set(params)) == len(params))
        self._params[key] = params if ok else None
        return self._params[key]

    def rule_body(self, rule):
        """The compiled solutions of a rule's body."""
        fn = self._rule_bodies.get(id(rule))
        if fn is None:
            fn = self._rule_bodies[id(rule)] = compile_solutions(rule.body, self)
        return fn

    def context_of(self, plan):
        """The compiled first-solution test of a plan's context."""
        fn = self._contexts.get(plan.index)
        if fn is None:
            fn = self._contexts[plan.index] = compile_first(plan.context, self)
        return fn
