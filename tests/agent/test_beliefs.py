"""The belief base's annotations: adding merges them, removing takes away only what is named."""

from __future__ import annotations


def test_adding_a_belief_again_merges_its_annotations(host):
    h = host("""
        !go.
        +!go <- +b(1)[source(x)]; +b(1)[source(y), level(3)]; .count(b(_), N); report(N);
                ?b(1)[source(x), source(y), level(3)]; report(merged).
    """)
    h.run()
    assert h.actions == ["report(1)", "report(merged)"]


def test_removing_one_source_keeps_the_belief_until_no_source_is_left(host):
    h = host("""
        !go.
        +!go <- +b(1)[source(x)]; +b(1)[source(y)];
                -b(1)[source(x)];
                if (b(1)[source(y)] & not b(1)[source(x)]) { report(y_left) };
                -b(1)[source(y)];
                if (not b(1)) { report(gone) }.
    """)
    h.run()
    assert h.actions == ["report(y_left)", "report(gone)"]


def test_a_percept_the_agent_also_believes_outlives_its_perception(host):
    h = host("""
        +door(open)[source(percept)] <- +door(open).
        -door(open)[source(percept)] <- .count(door(open)[source(self)], N); report(N).
    """)
    h.run(percepts="door(open)")
    h.run(percepts="")
    assert h.actions == ["report(1)"]  # the percept went; the agent's own belief stayed
