"""Plan bodies: `while` and its re-test rule, `if`/`elif`/`else`, `|` in conditions and rules."""

from __future__ import annotations


def test_while_retests_its_condition_from_the_bindings_it_started_with(host):
    # N is bound afresh at each test: kept from the last pass, c(0) would fail after -+c(1)
    h = host("""
        c(0).
        !go.
        +!go <- Step = 1;
                while (c(N) & N < 3) { -+c(N + Step); report(N) };
                ?c(F); report(done, F).
    """)
    h.run()
    assert h.actions == ["report(0)", "report(1)", "report(2)", "report(done,3)"]


def test_while_whose_condition_fails_at_once_runs_nothing(host):
    h = host("!go.\n+!go <- while (false) { report(never) }; report(after).")
    h.run()
    assert h.actions == ["report(after)"]


def test_if_elif_else_takes_the_first_branch_that_holds(host):
    h = host("""
        name(3, three).
        !go.
        +!go <- !level(5); !level(3); !level(1).
        +!level(L) <- if (L > 4) { report(high, L) }
                      elif (name(L, Name)) { report(named, Name) }
                      elif (L > 2) { report(mid, L) }
                      else { report(low, L) }.
    """)
    h.run()
    assert h.actions == ["report(high,5)", "report(named,three)", "report(low,1)"]


def test_or_tries_the_left_side_first_in_contexts_conditions_and_rules(host):
    h = host("""
        a(1). b(2).
        either(X) :- a(X) | b(X).
        !go.
        +!go <- .findall(X, either(X), L); report(L); !pick;
                if (a(9) | b(Y)) { report(cond, Y) }.
        +!pick : b(X) | a(X) <- report(context, X).
    """)
    h.run()
    assert h.actions == ["report([1,2])", "report(context,2)", "report(cond,2)"]
