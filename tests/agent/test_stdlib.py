"""Internal actions: goals and intentions, lists and strings, beliefs."""

from __future__ import annotations


def test_desire_sees_pending_goals_intend_only_adopted_ones(host):
    h = host("""
        !a.
        +!a <- !!b; .desire(b); report(desired); !check.
        +!check : .intend(b) <- report(intended).
        +!check <- report(not_intended).
        +!b <- .wait(1000).
    """, clock=lambda: 0.0)
    h.run()
    assert h.actions == ["report(desired)", "report(intended)"]


def test_succeed_goal_ends_a_goal_as_achieved(host):
    h = host("""
        !main. !stopper.
        +!main <- !long; report(after_long).
        +!long <- .wait(1000); report(never).
        +!stopper <- .wait(10); .succeed_goal(long).
    """, clock=lambda: now[0])
    now = [0.0]
    h.run()
    now[0] = 0.5  # the stopper wakes, the long wait has not elapsed
    h.run()
    assert h.actions == ["report(after_long)"]


def test_fail_goal_triggers_the_failure_plan(host):
    h = host("""
        !main. !stopper.
        +!main <- !long; report(after_long).
        +!long <- .wait(1000); report(never).
        -!long <- report(long_failed).
        +!stopper <- .wait(10); .fail_goal(long).
    """, clock=lambda: now[0])
    now = [0.0]
    h.run()
    now[0] = 0.5
    h.run()
    assert h.actions == ["report(long_failed)", "report(after_long)"]


def test_drop_intention_removes_it_without_failure(host):
    h = host("""
        !work. !boss.
        +!work <- .wait(1000); report(never).
        -!work <- report(failed).
        +!boss <- .drop_intention(work); report(dropped).
    """, clock=lambda: 0.0)
    h.run()
    assert h.actions == ["report(dropped)"]
    assert not h.agent.waiting


def test_lists_strings_and_ranges(host):
    h = host("""
        !go.
        +!go <- .length([a, b, c], N); .nth(1, [a, b, c], X); .concat([1], [2, 3], L);
                .findall(I, .range(I, 1, 9, 4), R); .concat("ab", "cd", S);
                report(N, X, L, R, S).
    """)
    h.run()
    assert h.actions == ['report(3,b,[1,2,3],[1,5,9],"abcd")']


def test_nth_out_of_range_fails_the_intention_with_a_warning(host):
    h = host("!go.\n+!go <- .nth(5, [a], X); report(X).")
    h.run()
    assert h.actions == []
    assert "out of range" in h.agent.warnings[0]


def test_abolish_and_my_name(host):
    h = host("""
        p(1). p(2). q(1).
        !go.
        +!go <- .abolish(p(_)); .count(p(_), N); .count(q(_), M); .my_name(Me); report(N, M, Me).
    """, name="bob")
    h.run()
    assert h.actions == ["report(0,1,bob)"]


def test_drop_all_intentions_keeps_the_caller(host):
    h = host("""
        !slow. !reset.
        +!slow <- .wait(1000); report(never).
        +!reset <- .drop_all_intentions; report(still_here).
    """, clock=lambda: 0.0)
    h.run()
    assert h.actions == ["report(still_here)"]


DROPS = """
    !sleep. !reset.
    +!sleep <- .wait(1000); report(woke).
    +!reset <- .{drop}; report(still_here).
    +p1 <- report(p1).
    +p2 <- report(p2).
"""


def _after_drop(host, drop: str) -> list[str]:
    """What runs when `.drop` comes while `sleep` waits and two percept events are queued."""
    now = [0.0]
    h = host(DROPS.replace("{drop}", drop), clock=lambda: now[0])
    h.run(percepts="p1;p2")
    now[0] = 2.0  # long after the wait
    h.run(percepts="p1;p2")
    return h.actions


def test_drop_all_desires_drops_events_and_intentions_but_not_the_caller(host):
    assert _after_drop(host, "drop_all_desires") == ["report(still_here)"]


def test_drop_all_events_drops_only_the_events(host):
    assert _after_drop(host, "drop_all_events") == ["report(still_here)", "report(woke)"]


def test_drop_all_intentions_keeps_the_events(host):
    actions = _after_drop(host, "drop_all_intentions")
    assert actions[0] == "report(still_here)" and sorted(actions[1:]) == ["report(p1)",
                                                                          "report(p2)"]


def test_println_writes_its_arguments_as_one_line(host):
    h = host('!go.\n+!go <- .println("x=", 1, " ", [a, b], " ", "s").')
    h.run()
    assert h.printed == ["x=1 [a,b] s"]
