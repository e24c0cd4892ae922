"""Jason's percept order, against Jason itself: hash codes and the queues of real belief updates.

The vectors come from Jason 3.2.2's own logs beside the conformance traces (`*.events`: each
percept with its Java hash, the events each update queued, and the whole queue after it), and
the Java collection cases from OpenJDK 17 (String.hashCode, and HashSet iteration orders).
"""

from __future__ import annotations

import re

import pytest

from agent.beliefs import BeliefBase
from agent.jason_percept_order import (
    PerceptSet,
    belief_update,
    hash_set_order,
    literal_hash,
    string_hash,
)
from agent.parser import parse_literal
from agent.replay import PerceptCache, load_agent, run_tick
from agent.terms import Literal

TRACES = [("bench", "bench-seed42"), ("hermes", "hermes-seed1"), ("features", "features-seed5")]
_JASON_NEGATIVE = re.compile(r"(?<=[(,])\((-[0-9.]+)\)")  # Jason prints -(0.4) as (-0.4)
_VARIABLE = re.compile(r"\b_[A-Za-z0-9_]*")

# (percept, its hash in Jason's log): negative numbers are the structure -(x), -0.00 too
LOGGED_HASHES = [
    ("hasTrip", -2053213152),
    ("dockVisible", -1310659328),
    ("bumperPressed", -2055959424),
    ("navigationInstruction(none)", -218385814),
    ("navigation(dock)", 1357818753),
    ("tick(13)", 1548367109),
    ("member(0)", 467034331),
    ("divide(44,3)", 213353142),
    ("intersection(3.65,2.74,4.74)", 1714555735),
    ("facingWall(0.464,1.12)", 2136027181),
    ("facingWall(0.479,-4.61)", 1609564885),
    ("facingWall(0.658,-0.4)", 1609556597),
    ("facingWall(0.427,-0.00)", 1609556597),
    ("measure(-1.45)", 411852726),
]


@pytest.mark.parametrize(("text", "jason"), LOGGED_HASHES)
def test_hash_codes_are_the_ones_in_jasons_log(text, jason):
    assert literal_hash(parse_literal(text)) == jason


@pytest.mark.parametrize("script", [script for _, script in TRACES])
def test_every_hash_in_jasons_log_is_ours(shared, script):
    logged = {}
    for line in (shared / "conformance" / f"{script}.events").read_text().splitlines():
        for item in line.split(" | ")[1].removeprefix("percepts:").split():
            text, _, jason = item.rpartition("#")
            logged[_JASON_NEGATIVE.sub(r"\1", text)] = int(jason)
    differ = {t: h for t, h in logged.items() if literal_hash(parse_literal(t)) != h}
    assert not differ and len(logged) > 1000 and any("-" in t for t in logged)


def test_a_leading_minus_is_a_structure_not_a_number():
    # Jason: -0.4 is -(0.4), so f(0.3,-0.4) and f(0.3,0.4) differ although (int) 0.4 == 0
    assert literal_hash(parse_literal("f(0.3,-0.4)")) != literal_hash(parse_literal("f(0.3,0.4)"))
    assert literal_hash(parse_literal("f(-0.00)")) != literal_hash(parse_literal("f(0.00)"))
    assert literal_hash(parse_literal("f(-0.4)")) == literal_hash(parse_literal("f(-0.00)"))


def test_string_hash_is_javas():
    assert string_hash("default") == 1544803905
    assert string_hash("tick") == 3559837
    assert string_hash("facingWall") == 591222980
    assert string_hash("bumperPressed") == 694203967
    assert string_hash("ä€x") == 478512  # UTF-16 code units, not bytes


def test_strong_negation_adds_3271():
    assert literal_hash(parse_literal("~hasTrip")) == -2053213152 + 3271


# Real updates: (the tick before, the tick, the predicates with a -p plan, the events queued)
UPDATES = [
    ("hasTrip;navigation(right);facingWall(0.691,-10.37)",  # bench.asl, tick 663
     "navigation(dock);dockVisible;facingWall(0.488,0.24)", {"hasTrip"},
     ["-hasTrip", "+dockVisible", "+facingWall(0.488,0.24)", "+navigation(dock)"]),
    ("tick(107);item(4);item(8);item(13);item(15);item(19)",  # features.asl, tick 108
     "tick(108);item(4);item(7);item(8);item(13);item(15);item(19);member(0)", {"item"},
     ["+tick(108)", "+item(7)", "+member(0)"]),
    ("tick(108);item(4);item(7);item(8);item(13);item(15);item(19);member(0)",  # tick 109
     "tick(109);item(4);item(7);item(8);item(13);item(15)", {"item"},
     ["-item(19)", "+tick(109)"]),
    ("facingWall(0.529,-6.03);intersection(3.12,3.53,2.24)",  # hermes.asl, tick 259
     "facingWall(0.496,-5.15);navigationInstruction(dock)", set(),
     ["+navigationInstruction(dock)", "+facingWall(0.496,-5.15)"]),
    ("hasTrip;navigation(forward);facingWall(0.752,2.62)",  # bench.asl, tick 35
     "hasTrip;navigation(forward);facingWall(0.7,-2.86);bumperPressed", {"hasTrip"},
     ["+bumperPressed", "+facingWall(0.7,-2.86)"]),
]


def _percepts(line: str) -> list:
    return [parse_literal(p) for p in line.split(";") if p]


@pytest.mark.parametrize(("before", "now", "heard", "jason"), UPDATES)
def test_real_updates_queue_jasons_events_in_jasons_order(before, now, heard, jason):
    beliefs = BeliefBase()
    belief_update(beliefs, _percepts(before), lambda lit: True)
    events = belief_update(beliefs, _percepts(now), lambda lit: lit.functor in heard)
    assert [str(e).replace("[source(percept)]", "") for e in events] == jason
    assert all(str(e).endswith("[source(percept)]") for e in events)


def test_arrival_order_keeps_the_hosts_order():
    beliefs = BeliefBase()
    line = "navigation(dock);dockVisible;facingWall(0.488,0.24)"
    events = belief_update(beliefs, _percepts(line), lambda lit: True, jason_order=False)
    assert [str(e.literal.without_annots()) for e in events] == line.split(";")


def _keys(hashes):
    keys = []
    for i, h in enumerate(hashes):
        lit = Literal(f"k{i}")
        lit.jhash = h
        keys.append(lit)
    return keys


def test_fresh_set_order_matches_java():
    # java: new HashSet<>() of keys with these hash codes, added in this order, iterates as below
    cases = [
        ([0x85748C80 - (1 << 32), 0x5E8A00F8], ["k1", "k0"]),
        ([17, 1, 33, 49, 2, 65536, -5, 0x7FFFFFFF],
         ["k7", "k0", "k1", "k2", "k3", "k5", "k4", "k6"]),
        ([3 + 16 * i for i in range(13)],  # the 13th key grows the table to 32 buckets
         [f"k{i}" for i in range(0, 13, 2)] + [f"k{i}" for i in range(1, 13, 2)]),
    ]
    for hashes, expected in cases:
        keys = _keys(hashes)
        assert [k.functor for k in hash_set_order(keys, len(keys))] == expected


def test_the_belief_bases_percept_set_keeps_its_capacity_like_java():
    # java: add 13 keys (table grows to 32), remove 12, add two more: iteration [k12, y, x]
    order = PerceptSet()
    keys = _keys([i * 16 + 1 for i in range(13)])
    for k in keys:
        order.add(k.functor, k)
    for k in keys[:12]:
        order.discard(k.functor)
    x, y = _keys([17 + 32, 2])
    order.add("x", x)
    order.add("y", y)
    assert order.ordered() == ["k12", "y", "x"]


def _event_text(text: str) -> str:
    """An event as text both logs agree on: numbers as floats, variables unnamed."""
    text = _VARIABLE.sub("_", _JASON_NEGATIVE.sub(r"\1", text))
    op, kind, rest = text[0], "", text[1:]
    if rest[:1] in "!?":
        kind, rest = rest[0], rest[1:]
    return op + kind + str(parse_literal(rest))


def _events(field: str) -> list[str]:
    """The events of a log field, split at top-level spaces (Jason's internal kqml ones left
    out)."""
    out, depth, start = [], 0, 0
    field = field.strip() + " "
    for i, ch in enumerate(field):
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        elif ch == " " and depth == 0:
            if field[start:i] and "kqml::" not in field[start:i]:
                out.append(field[start:i].rsplit("#", 1)[0])
            start = i + 1
    return out


def _jason_log(path) -> dict:
    """Jason's updates by tick: (events queued, queue after)."""
    log = {}
    for line in path.read_text().splitlines():
        head, _, added, queue = line.split(" | ")
        log[int(head.split()[1])] = (
            [_event_text(e) for e in _events(added.removeprefix("added:"))],
            [_event_text(e) for e in _events(queue.removeprefix("queue:"))])
    return log


class UpdateLog:
    """Our updates by tick while a script replays: (events queued, queue after), for the ticks
    Jason logged and wherever events were queued."""

    def __init__(self, agent, logged: set):
        self.agent, self.logged, self.tick, self.updates = agent, logged, 0, {}
        self._sense = agent.sense
        agent.sense = self.sense

    def sense(self) -> None:
        agent = self.agent
        before = len(agent.events)
        self._sense()
        first = self.tick not in self.updates  # a tick's percepts change at its first cycle
        if first and (len(agent.events) > before or self.tick in self.logged):
            queue = [_event_text(str(e)) for e in agent.events]
            self.updates[self.tick] = (queue[before:], queue)

    def replay(self, lines) -> dict:
        cache = PerceptCache()
        for self.tick, text in enumerate(lines):
            run_tick(self.agent, cache.line(text))
        return self.updates


@pytest.mark.parametrize(("program", "script"), TRACES)
def test_every_update_of_the_trace_queues_what_jason_queued(shared, program, script):
    conf = shared / "conformance"
    jason = _jason_log(conf / f"{script}.events")
    lines = (conf / f"{script}.percepts").read_text().splitlines()
    agent = load_agent(conf / f"{program}.asl", output=lambda text: None)
    ours = UpdateLog(agent, set(jason)).replay(lines)
    differ = [t for t in sorted(set(jason) | set(ours)) if jason.get(t) != ours.get(t)]
    assert not differ, (differ[:5], [(jason.get(t), ours.get(t)) for t in differ[:2]])
    assert sum(len(added) > 1 for added, _ in jason.values()) > 100  # orders were tested


def test_a_pending_wait_hears_every_removal(host):
    for program, heard in (("+!go <- .wait(1000); report(done).", ["-p[source(percept)]"]),
                           ("+!go <- report(done).", [])):
        h = host("!go.\n" + program, clock=lambda: 0.0)
        h.run(percepts="p")  # +p is queued and discarded: no plan for it
        h.agent.perceive([])
        h.agent.sense()
        assert [str(e) for e in h.agent.events] == heard


def test_an_unknown_percept_order_is_refused(host):
    with pytest.raises(ValueError, match="percept_order is 'jason' or 'arrival', not 'hash'"):
        host("!go.", percept_order="hash")
