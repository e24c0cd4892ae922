"""The agent's compiled program parts: plan contexts, rule bodies, plain trigger parameters.

Each is built on first use and kept per agent (the closures capture the agent's beliefs and
internal actions), so a plan's context is analysed once, not at every reasoning cycle; the
relevant plans of a trigger are kept with their parameters and compiled contexts.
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

    def options(self, key: tuple) -> list:
        """The plans relevant to a trigger key, in source order, each as (plan, trigger
        parameters or None, compiled context or None)."""
        found = self._options.get(key)
        if found is None:
            found = self._options[key] = [
                (plan, self._trigger_params(plan),
                 None if plan.context is None else self.context_of(plan))
                for plan in self.plans.get(key, ())]
        return found

    def context_of(self, plan):
        """The compiled first-solution test of a plan's context."""
        fn = self._contexts.get(plan.index)
        if fn is None:
            fn = self._contexts[plan.index] = compile_first(plan.context, self)
        return fn
