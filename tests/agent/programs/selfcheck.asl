/* A program that checks itself: every check issues pass(Name) or fail(Name). */
n(3). items([4, 1, 3]).
double(X, Y) :- Y = X * 2.
len([], 0).
len([_|T], N) :- len(T, M) & N = M + 1.

!run.
+!run <- !check(rules); !check(lists); !check(loops); !check(failure); !check(goals);
    !check(contexts); done.

+!check(rules) : double(21, 42) & not double(1, 3) <- pass(rules).
+!check(lists) : items(L) & len(L, 3) & .member(3, L) & .nth(0, L, 4) <- pass(lists).
+!check(loops) <- S = 0; -+acc(0);
    for (.member(X, [1, 2, 3])) { ?acc(A); -+acc(A + X) };
    ?acc(T);
    if (T == 6) { pass(loops) } else { fail(loops) }.
+!check(failure) <- !boom; pass(failure).
+!boom <- .fail.
-!boom <- true.
+!check(goals) <- !!side; if (sided) { fail(goals_not_async) }; !await_side(10).
+!side <- +sided.
+!await_side(_) : sided <- pass(goals).
+!await_side(N) <- if (N > 0) { .wait(0); !await_side(N - 1) } else { fail(goals) }.
+!check(contexts) <- !either; !intended.
+!either : n(X) | X = 7 <- if (X == 3) { pass(either) } else { fail(either) }.
+!intended : .intend(check(contexts)) & not .intend(check(rules)) <- pass(contexts).
+!check(X) <- fail(X).
