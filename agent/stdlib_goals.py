"""Internal actions on goals and intentions: .intend, .desire, .drop_*, .succeed/fail_goal."""

from __future__ import annotations

from .intentions import SUSPEND, Intention
from .terms import Literal
from .unify import unify


def _intend(agent, args, s, ctx):
    goal = args[0]
    return _intend_solutions(agent, goal, s)


def _intend_solutions(agent, goal, s):
    for i in agent.all_intentions():
        s1 = i.intends(goal, s, unify)
        if s1 is not None:
            yield s1


def _desire(agent, args, s, ctx):
    goal = args[0]
    return _desire_solutions(agent, goal, s)


def _desire_solutions(agent, goal, s):
    selected = [agent.selected_event] if agent.selected_event is not None else []
    events = selected + list(agent.events)
    for ev in events:
        if ev.op == "+" and ev.kind == "achieve":
            s1 = dict(s)
            if unify(goal, ev.literal, s1):
                yield s1
    yield from _intend_solutions(agent, goal, s)


def _current(ctx) -> Intention | None:
    return ctx[0] if ctx is not None else None


def _drop_intention(agent, args, s, ctx):
    current = _current(ctx)
    if not args:
        return SUSPEND
    dropped_current = False
    for i in list(agent.all_intentions()):
        if i.intends(args[0], s, unify) is not None:
            agent.drop_intention(i)
            dropped_current = dropped_current or i is current
    return SUSPEND if dropped_current else True


def _drop_desire(agent, args, s, ctx):
    goal = args[0]
    keep = []
    for ev in agent.events:
        if ev.op == "+" and ev.kind == "achieve" and unify(goal, ev.literal, dict(s)):
            continue
        keep.append(ev)
    agent.events.clear()
    agent.events.extend(keep)
    return _drop_intention(agent, args, s, ctx)


def _drop_all_intentions(agent, args, s, ctx):
    agent.running.clear()
    agent.pending_actions.clear()
    agent.waiting.clear()
    keep = [ev for ev in agent.events if ev.intention is None]
    agent.events.clear()
    agent.events.extend(keep)
    return True


def _drop_all_desires(agent, args, s, ctx):
    _drop_all_intentions(agent, args, s, ctx)
    agent.events.clear()
    return True


def _drop_all_events(agent, args, s, ctx):
    agent.events.clear()
    return True


def _drop_goal(agent, i: Intention, goal: Literal, s: dict) -> int:
    """Pops `i` down to below the lowest IM adopted for `goal`; returns that depth or -1."""
    depth = -1
    for k, im in enumerate(i.stack):
        if im.op == "+" and im.kind == "achieve" and unify(goal, im.literal, dict(s)):
            depth = k
            break
    if depth >= 0:
        del i.stack[depth:]
    return depth


def _succeed_goal(agent, args, s, ctx):
    goal = args[0]
    current = _current(ctx)
    for i in list(agent.all_intentions()):
        if _drop_goal(agent, i, goal, s) < 0:
            continue
        if i is current:
            continue
        agent.drop_intention(i)  # out of waits, pending actions and events: it runs on
        if i.stack and i.top.steps:
            i.top.steps.pop()  # the `!g` that called the goal is done
            i.top.ret = None
            agent.running.append(i)
            agent.clear_intention(i)
    return True


def _fail_goal(agent, args, s, ctx):
    from .failure import find_failure_event

    goal = args[0]
    current = _current(ctx)
    for i in list(agent.all_intentions()):
        before = list(i.stack)
        depth = _drop_goal(agent, i, goal, s)
        if depth < 0:
            continue
        i.stack[:] = before
        im = before[depth]
        agent.drop_intention(i)
        ev = find_failure_event(agent, i, im.op, im.kind, im.literal, depth)
        if ev is not None:
            agent.events.append(ev)
        elif i is not current:
            agent.warn(f".fail_goal({goal}): no failure plan; intention dropped")
    return SUSPEND if current is not None and any(
        e.intention is current for e in agent.events) else True


GOAL_ACTIONS = {
    "intend": _intend,
    "desire": _desire,
    "drop_intention": _drop_intention,
    "drop_desire": _drop_desire,
    "drop_all_intentions": _drop_all_intentions,
    "drop_all_desires": _drop_all_desires,
    "drop_all_events": _drop_all_events,
    "succeed_goal": _succeed_goal,
    "fail_goal": _fail_goal,
}
