"""The reasoning cycle: beliefs, rules, goals, failure, intentions, the host interface."""

from __future__ import annotations

import random


def test_rules_backtrack_and_recurse(host):
    h = host("""
        edge(a, b). edge(b, c). edge(c, d).
        path(X, Y) :- edge(X, Y).
        path(X, Y) :- edge(X, Z) & path(Z, Y).
        !go.
        +!go <- .findall(Y, path(a, Y), L); report(L); .count(path(_, d), N); report(N).
    """)
    h.run()
    assert h.actions == ["report([b,c,d])", "report(3)"]


def test_arithmetic_div_mod_and_math_functions(host):
    h = host("""
        !go.
        +!go <- report(7 div 2, -7 div 2, -7 mod 3, 7 / 2, 2 ** 10, -(3));
                report(math.round(-2.5), math.floor(-1.5), math.abs(-2), math.max(1, 4)).
    """)
    h.run()
    assert h.actions == ["report(3,-3,-1,3.5,1024,-3)", "report(-2,-2,2,4)"]


def test_percepts_produce_add_and_delete_events(host):
    h = host("""
        +seen(X)[source(percept)] <- report(added, X).
        -seen(X) <- report(gone, X).
    """)
    h.run(percepts="seen(1)")
    h.run(percepts="seen(2)")
    assert h.actions == ["report(added,1)", "report(gone,1)", "report(added,2)"]


def test_strong_negation_and_belief_updates(host):
    h = host("""
        ~raining. count(0).
        !go.
        +!go : ~raining <- -~raining; +raining; -+count(5); ?count(C); report(C);
                           if (raining & not ~raining) { report(wet) } else { report(dry) }.
    """)
    h.run()
    assert h.actions == ["report(5)", "report(wet)"]


def test_failure_plan_handles_a_failed_goal(host):
    h = host("""
        !top.
        +!top <- !risky(3); report(after).
        +!risky(N) : N > 2 <- .fail.
        -!risky(N)[error(E)] <- report(recovered, N, E).
    """)
    h.run()
    assert h.actions == ["report(recovered,3,ia_failed)", "report(after)"]


def test_unhandled_failure_drops_intention_with_a_warning(host):
    h = host("""!top.
+!top <- !g.
+!g <- ?missing(X); report(never).
""")
    h.run()
    assert h.actions == []
    assert len(h.agent.warnings) == 1
    warning = h.agent.warnings[0]
    assert "test.asl:3:8" in warning and "+!g" in warning and "test_goal_failed" in warning


def test_goal_without_applicable_plan_warns_and_host_survives(host):
    h = host("!g(1).\n+!g(2) <- report(two).")
    h.run()
    assert h.actions == []
    assert "no applicable plan for goal +!g(1)" in h.agent.warnings[0]


def test_runtime_error_fails_only_that_intention(host):
    h = host("""
        !bad. !good.
        +!bad <- X = foo; report(X + 1).
        +!good <- report(fine).
    """)
    h.run()
    assert h.actions == ["report(fine)"]
    assert "not numbers" in h.agent.warnings[0]


def test_tail_recursion_keeps_the_stack_flat(host):
    h = host("""
        !loop(0).
        +!loop(N) : N < 100000 <- !loop(N + 1).
        +!loop(N) <- report(N).
    """)
    deepest = 0
    agent = h.agent
    for _ in range(400000):
        action = agent.step()
        for i in list(agent.running) + [e.intention for e in agent.events if e.intention]:
            deepest = max(deepest, len(i.stack))
        if action is not None:
            h.actions.append(str(action))
            break
    assert h.actions == ["report(100000)"]
    assert deepest <= 2


def test_test_goal_plans_return_values(host):
    h = host("""
        !go.
        +!go <- ?answer(21, A); report(A).
        +?answer(Q, A) <- A = Q * 2.
    """)
    h.run()
    assert h.actions == ["report(42)"]


def test_intend_drop_desire_and_succeed_goal(host):
    h = host("""
        !count(3). !watch.
        +!count(0) <- report(zero).
        +!count(N) <- report(N); !count(N - 1).
        +!watch : .intend(count(_)) <- .drop_desire(count(_)); report(dropped).
        +!watch <- report(nothing).
    """)
    h.run()
    assert h.actions[-1] == "report(dropped)"
    assert "report(zero)" not in h.actions


def test_async_action_result_arrives_later(host):
    h = host("""
        !ask.
        +!ask <- request; report(asked).
        +answer(X) <- report(got, X).
    """)
    agent = h.agent
    action = None
    while action is None:
        action = agent.step()
    assert str(action) == "request"
    for _ in range(5):  # the intention waits for the result
        assert agent.step() is None
    agent.feedback(action, True)
    h.run(percepts="answer(7)")
    # Jason's order: the new event's intention is queued before the resumed one.
    assert h.actions == ["report(got,7)", "report(asked)"]


def test_failed_action_fails_the_goal(host):
    h = host("!go.\n+!go <- move; report(moved).\n-!go[error(E)] <- report(failed, E).")
    agent = h.agent
    action = None
    while action is None:
        action = agent.step()
    agent.feedback(action, False, "blocked")
    h.run()
    assert h.actions == ["report(failed,action_failed)"]


def test_math_random_draws_from_the_agents_generator(host):
    source = "!go.\n+!go <- X = math.random; Y = math.random(10); report(X, Y)."
    runs = []
    for seed in (7, 7, 8):
        h = host(source, rng=random.Random(seed))
        h.run()
        runs.append(h.actions)
    draws = random.Random(7)
    x, y = draws.random(), draws.random() * 10
    assert runs[0] == runs[1] == [f"report({x!r},{y!r})"]
    assert runs[2] != runs[0]  # another seed, other numbers


def test_wait_resumes_once_the_agent_clock_has_moved_that_many_ms(host):
    now = [0.0]
    h = host("!go.\n+!go <- .wait(500); report(woke).", clock=lambda: now[0])
    h.run()
    assert h.actions == []  # the clock has not moved
    now[0] = 0.499
    h.run()
    assert h.actions == []  # 499 ms: still waiting
    now[0] = 0.5
    h.run()
    assert h.actions == ["report(woke)"]


def test_host_registers_internal_actions(host):
    calls = []

    def beep(agent, args, s, ctx):
        calls.append(args[0])
        return True

    h = host("!go.\n+!go <- .beep(3); report(done).", internal_actions={"beep": beep})
    h.run()
    assert calls == [3.0] and h.actions == ["report(done)"]


def test_print_output_and_strings(host):
    h = host('!go.\n+!go <- .concat("a", 1, b, S); .print("x=", S, " ", [1, 2]); .length(S, N); '
             "report(N).")
    h.run()
    assert h.printed == ["x=a1b [1,2]"]
    assert h.actions == ["report(3)"]


def test_memoised_rules_follow_belief_changes(host):
    h = host("""
        rate(2).
        scaled(X, Y) :- rate(R) & Y = X * R.
        !go.
        +!go <- ?scaled(3, A); report(A); -+rate(5); ?scaled(3, B); report(B);
                .count(scaled(3, _), N); report(N).
    """)
    h.run()
    assert h.actions == ["report(6)", "report(15)", "report(1)"]


def test_rules_with_internal_actions_are_not_memoised(host):
    h = host("""
        busy :- .intend(work).
        !work. !check.
        +!work <- .wait(10); done.
        +!check : busy <- report(busy).
        +!check <- report(idle).
    """, clock=lambda: 0.0)
    h.run()
    assert h.actions == ["report(busy)"]


def test_broken_internal_actions_and_contexts_fail_only_their_intention(host):
    def broken(agent, args, s, ctx):
        raise RuntimeError("sensor unplugged")

    h = host("""
        !a. !b. !c.
        +!a <- .broken; report(never).
        +!b : X = 1 / 0 <- report(never).
        +!b <- report(b_fallback).
        +!c <- report(c_runs).
    """, internal_actions={"broken": broken})
    h.run()
    assert h.actions == ["report(b_fallback)", "report(c_runs)"]
    assert any("sensor unplugged" in w and "test.asl:3" in w for w in h.agent.warnings)
    assert any("division by zero" in w for w in h.agent.warnings)
