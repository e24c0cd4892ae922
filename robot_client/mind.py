"""What a robot's BDI agent has in mind, in the compact form its heartbeat carries.

The `mind` of a state report (the contract's optional field): the layer it is in, its
intentions (each as its stack of goals, outermost first, with their bindings), and the beliefs
that drive them: its own notes (`hasTrip`, `navigation(X)`, `requestingTrip`, ...) and what it
perceives now. The configuration's beliefs (speeds, setpoints) stand still and are left out.
"""

from __future__ import annotations

from collections.abc import Iterable

from agent.runtime import Agent
from agent.terms import Literal, plain_str
from agent.unify import resolve

MAX_INTENTIONS = 12  # as many as the contract's Mind takes
MAX_BELIEFS = 32
MAX_TEXT = 200  # characters of one intention or belief


def standing_beliefs(agent: Agent) -> frozenset[str]:
    """The predicates the agent believes before it runs (its configuration), left out of its
    mind since they never change."""
    return frozenset(lit.functor for lit in agent.beliefs.facts())


def mind_summary(agent: Agent, layer: str, standing: frozenset[str]) -> dict:
    """The agent's mind now: its layer, its intentions and the beliefs that drive them."""
    intentions = [intention_text(i) for i in agent.all_intentions()]
    beliefs = sorted(belief_texts(agent.beliefs.facts(), standing))
    return {"layer": layer, "intentions": intentions[:MAX_INTENTIONS],
            "beliefs": beliefs[:MAX_BELIEFS]}


def intention_text(intention) -> str:
    """One intention as the triggers of its stack, outermost first:
    `+intersection(3.1,2.9,4) > !handleIntersection(l_turn) > !turn(1.05)`."""
    return _clip(" > ".join(_trigger_text(im) for im in intention.stack))


def belief_texts(facts: Iterable[Literal], standing: frozenset[str]) -> list[str]:
    """The beliefs worth showing: every fact but the standing ones, without annotations."""
    return [_clip(plain_str(lit.without_annots())) for lit in facts
            if lit.functor not in standing]


def _trigger_text(im) -> str:
    op = im.op if im.op == "-" or im.kind == "belief" else ""
    mark = {"achieve": "!", "test": "?"}.get(im.kind, "")
    return op + mark + plain_str(resolve(im.literal.without_annots(), im.s))


def _clip(text: str) -> str:
    return text if len(text) <= MAX_TEXT else text[: MAX_TEXT - 1] + "…"
