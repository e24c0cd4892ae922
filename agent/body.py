"""Running one step of a plan body (Jason's ExecInt), and passing results back to callers."""

from __future__ import annotations

from . import failure
from .ast import Step
from .beliefs import SOURCE_SELF, has_source, with_source
from .expr import EvalError
from .intentions import SUSPEND, ActionExec, Event, IntendedMeans, Intention
from .logic import first_solution, solve
from .terms import Literal, Var
from .unify import _rename, rename_free, resolve


def execute(agent, i: Intention) -> bool:
    """Runs the current step of `i`'s top plan; False when the intention left the queue."""
    im = i.top
    if not im.steps:
        agent.update_intention(i)
        return True
    step = im.steps[-1]
    try:
        return _RUN[step.kind](agent, i, im, step)
    except EvalError as exc:
        failure.fail_intention(agent, i, "eval_error", str(exc), step)
        return False
    except Exception as exc:  # a broken internal action must not bring the host down
        failure.fail_intention(agent, i, "internal_error", f"{type(exc).__name__}: {exc}", step)
        return False


def _achieve(agent, i: Intention, im: IntendedMeans, step: Step) -> bool:
    lit = _goal_literal(agent, im, step)
    if lit is None:
        failure.fail_intention(agent, i, "body_var_without_value", "unbound goal", step)
        return False
    agent.events.append(Event("+", "achieve", lit, i))
    return False


def _goal_literal(agent, im: IntendedMeans, step: Step):
    """The event literal of `!g`/`?g`: bound, its free variables fresh, `source(self)` added."""
    term = step.term
    renaming: dict = {}
    if type(term) is not Literal:
        term = rename_free(term, im.s, renaming, agent.functions)
        if type(term) is not Literal:
            return None
        im.ret = renaming
        return with_source(term, SOURCE_SELF)
    s, fns = im.s, agent.functions
    args = term.args
    if not term.ground:
        args = tuple([_rename(resolve(a, s, fns), renaming) for a in args])
    annots = term.annots
    if annots and not term.ground:
        annots = tuple([_rename(resolve(a, s, fns), renaming) for a in annots])
    if not has_source(term):
        annots = annots + (SOURCE_SELF,)
    im.ret = renaming
    return Literal(term.functor, args, annots, term.neg)


def _achieve_nf(agent, i: Intention, im: IntendedMeans, step: Step) -> bool:
    lit = rename_free(step.term, im.s, {}, agent.functions)
    agent.events.append(Event("+", "achieve", with_source(lit, SOURCE_SELF)))
    agent.update_intention(i)
    return True


def _test(agent, i: Intention, im: IntendedMeans, step: Step) -> bool:
    s = first_solution(step.term, im.s, agent)
    if s is not None:
        im.s = s
        agent.update_intention(i)
        return True
    if isinstance(step.term, Literal) and agent.has_plan_for("+", "test", step.term):
        lit = _goal_literal(agent, im, step)
        agent.events.append(Event("+", "test", lit, i))
        return False
    failure.fail_intention(agent, i, "test_goal_failed", f"failed to test '{step.term}'", step)
    return False


def _add(agent, i: Intention, im: IntendedMeans, step: Step, at_end: bool = False) -> bool:
    lit = with_source(_ground_literal(im, step), SOURCE_SELF)
    if agent.add_belief(lit, i, at_end):
        return False  # the intention waits in its `+b` event (Jason's same-focus rule)
    agent.update_intention(i)
    return True


def _add_end(agent, i, im, step) -> bool:
    return _add(agent, i, im, step, at_end=True)


def _delete(agent, i: Intention, im: IntendedMeans, step: Step) -> bool:
    lit = with_source(resolve(step.term, im.s, agent.functions), SOURCE_SELF)
    if agent.delete_belief(lit, im.s, i):
        return False  # the intention waits in its `-b` event
    agent.update_intention(i)
    return True


def _replace(agent, i: Intention, im: IntendedMeans, step: Step) -> bool:
    lit = with_source(_ground_literal(im, step), SOURCE_SELF)
    pattern = Literal(lit.functor, tuple(Var("_", True) for _ in lit.args), lit.annots, lit.neg)
    agent.delete_belief(pattern, dict(im.s), None)
    if agent.add_belief(lit, i):
        return False
    agent.update_intention(i)
    return True


def _ground_literal(im: IntendedMeans, step: Step) -> Literal:
    lit = _rename(resolve(step.term, im.s), {})
    if not isinstance(lit, Literal):
        raise EvalError(f"{step.term!r} is not a literal")
    return lit


def _action(agent, i: Intention, im: IntendedMeans, step: Step) -> bool:
    term = resolve(step.term, im.s, agent.functions)
    if isinstance(term, Var) or not isinstance(term, Literal):
        failure.fail_intention(agent, i, "body_var_without_value", "unbound action", step)
        return False
    agent.action = ActionExec(term, i)
    return True


def _internal_action(agent, i: Intention, im: IntendedMeans, step: Step) -> bool:
    call = step.term
    fn = agent.internal_actions[call.name]
    args = tuple(resolve(a, im.s, agent.functions) for a in call.args)
    result = fn(agent, args, im.s, (i, im, step))
    if result is True:
        agent.update_intention(i)
        return True
    if result is SUSPEND:
        return False
    if result is not False and result is not None:
        for s in result:
            im.s = s
            agent.update_intention(i)
            return True
    failure.fail_intention(agent, i, "ia_failed", "", step)
    return False


def _constraint(agent, i: Intention, im: IntendedMeans, step: Step) -> bool:
    s = first_solution(step.term, im.s, agent)
    if s is None:
        message = f"constraint {step.term} failed"
        failure.fail_intention(agent, i, "constraint_failed", message, step)
        return False
    im.s = s
    agent.update_intention(i)
    return True


def _if(agent, i: Intention, im: IntendedMeans, step: Step) -> bool:
    """Tests the first condition; an `elif` chain is a nested `if`, one test per step (Jason)."""
    im.steps.pop()
    (cond, block), rest = step.branches[0], step.branches[1:]
    s = first_solution(cond, im.s, agent)
    if s is not None:
        im.s = s
        im.steps.extend(reversed(block))
    elif rest:
        im.steps.append(Step("if", None, step.loc, rest, step.orelse))
    else:
        im.steps.extend(reversed(step.orelse))
    im.steps.append(_DONE)  # consumed by update_intention, as Jason removes the `if` step
    agent.update_intention(i)
    return True


class _WhileLoop:
    """A running `while`: the condition is re-tested from the bindings it started with."""

    __slots__ = ("kind", "step", "saved")

    def __init__(self, step: Step, saved: dict):
        self.kind = "while_next"
        self.step = step
        self.saved = saved


def _while(agent, i: Intention, im: IntendedMeans, step: Step) -> bool:
    im.steps[-1] = _WhileLoop(step, im.s)
    return _while_next(agent, i, im, im.steps[-1])


def _while_next(agent, i: Intention, im: IntendedMeans, loop: _WhileLoop) -> bool:
    cond, block = loop.step.branches[0]
    base = dict(loop.saved)
    base.update({k: v for k, v in im.s.items() if k not in _vars_of(cond)})
    s = first_solution(cond, base, agent)
    if s is not None:
        im.s = s
        im.steps.extend(reversed(block))
        im.steps.append(_DONE)
    else:
        im.s = base
    agent.update_intention(i)
    return True


def _vars_of(f, acc=None) -> set:
    acc = set() if acc is None else acc
    if isinstance(f, Var):
        acc.add(f)
    elif hasattr(f, "__slots__"):
        for name in f.__slots__:
            v = getattr(f, name, None)
            if isinstance(v, tuple):
                for x in v:
                    _vars_of(x, acc)
            elif not isinstance(v, (str, float, int, bool)) and v is not None:
                _vars_of(v, acc)
    return acc


class _ForLoop:
    """The state of a running `for`: the remaining solutions of its condition."""

    __slots__ = ("kind", "step", "solutions", "saved")

    def __init__(self, step: Step, solutions: list, saved: dict):
        self.kind = "for_next"
        self.step = step
        self.solutions = solutions
        self.saved = saved


def _for(agent, i: Intention, im: IntendedMeans, step: Step) -> bool:
    cond, _ = step.branches[0]
    solutions = list(solve(cond, im.s, agent))
    im.steps[-1] = _ForLoop(step, solutions[::-1], im.s)
    return _for_next(agent, i, im, im.steps[-1])


def _for_next(agent, i: Intention, im: IntendedMeans, loop: _ForLoop) -> bool:
    if loop.solutions:
        im.s = loop.solutions.pop()
        im.steps.extend(reversed(loop.step.branches[0][1]))
        im.steps.append(_DONE)
    else:
        im.s = loop.saved
    agent.update_intention(i)
    return True


class _Done:
    """A placeholder step, consumed at once by update_intention."""

    kind = "done"


_DONE = _Done()

_RUN = {
    "achieve": _achieve,
    "achieve_nf": _achieve_nf,
    "test": _test,
    "add": _add,
    "add_end": _add_end,
    "delete": _delete,
    "replace": _replace,
    "action": _action,
    "ia": _internal_action,
    "expr": _constraint,
    "if": _if,
    "while": _while,
    "while_next": _while_next,
    "for": _for,
    "for_next": _for_next,
}


def return_values(caller: IntendedMeans, callee: IntendedMeans) -> None:
    """Binds the caller's variables to what the finished sub-goal computed for them."""
    renaming: dict = {}
    bound = dict(caller.s)
    for var, term in caller.ret.items():
        value = resolve(term, callee.s)
        if not isinstance(value, Var):
            bound[var] = _rename(value, renaming)
    caller.s = bound
    caller.ret = None
