"""Plan failure: finding the `-!g` plan that handles it, or dropping the intention with a warning.

A failing action, test goal, internal action or constraint fails the intention; the nearest
goal on its stack that has a relevant failure plan `-!g` gets the event
`-!g[error(...), error_msg(...), code(...), code_src(...), code_line(...)]`. With none, the
intention is dropped and a warning names the goal, the plan and the source line.
"""

from __future__ import annotations

from .intentions import Event, Intention
from .terms import Literal, atom


def _annots(error: str, message: str, step) -> tuple:
    annots = [Literal("error", (atom(error),)), Literal("error_msg", (message,))]
    if step is not None and getattr(step, "loc", None) is not None:
        annots.append(Literal("code_src", (step.loc.file,)))
        annots.append(Literal("code_line", (float(step.loc.line),)))
    return tuple(annots)


def find_failure_event(agent, i: Intention | None, op: str, kind: str, lit: Literal,
                       depth: int) -> Event | None:
    """The `-!g` event for the failed goal or the nearest goal below it with a failure plan."""
    stack = i.stack if i is not None else []
    while True:
        if agent.has_plan_for("-", kind, lit):
            if op == "+" and kind != "belief":
                return Event("-", kind, lit, i, depth)
            return None
        if depth <= 0:
            return None
        depth -= 1
        im = stack[depth]
        op, kind, lit = im.op, im.kind, im.literal


def fail_intention(agent, i: Intention, error: str, message: str, step=None) -> None:
    """Fails the intention at its current step (Jason's generateGoalDeletion)."""
    im = i.top
    agent.drop_intention(i)
    ev = find_failure_event(agent, i, im.op, im.kind, im.literal, len(i.stack) - 1)
    if ev is not None:
        ev.literal = ev.literal.with_annots(ev.literal.annots + _annots(error, message, step))
        agent.events.append(ev)
        return
    where = f" at {step.loc}" if step is not None and getattr(step, "loc", None) else ""
    detail = f": {message}" if message else ""
    agent.warn(
        f"intention dropped: {error}{detail}{where}, in plan {im.plan.name()} "
        f"for {im.describe().split(' (plan')[0]}; no failure plan handles it "
        f"(stack: {i})"
    )


def no_applicable_plan(agent, ev: Event) -> None:
    """A goal event with no applicable plan fails its intention (or is dropped if external)."""
    i = ev.intention
    depth = len(i.stack) if i is not None else 0
    fail_ev = find_failure_event(agent, i, ev.op, ev.kind, ev.literal, depth)
    if ev.op == "+" and fail_ev is not None:
        message = f"no applicable plan for {ev}"
        fail_ev.literal = fail_ev.literal.with_annots(
            fail_ev.literal.annots + _annots("no_applicable", message, None))
        agent.events.append(fail_ev)
        return
    where = ""
    if i is not None and i.stack:
        step = i.top.current()
        loc = getattr(step, "loc", None)
        where = f" posted at {loc} by plan {i.top.plan.name()}" if loc else ""
    agent.warn(f"no applicable plan for goal {ev}{where}; intention dropped")
    if i is not None:
        agent.drop_intention(i)
