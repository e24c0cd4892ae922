"""The parser: the Jason dialect's syntax, and syntax errors naming file, line and column."""

from __future__ import annotations

import pytest

from agent.ast import Rel
from agent.lexer import AgentSyntaxError
from agent.parser import parse, parse_literal
from agent.runtime import Agent
from agent.stdlib import UnknownInternalAction
from agent.terms import ListTerm


def test_program_parts_are_recognised():
    prog = parse(
        """
        speed(0.4). ~raining.
        fast(X) :- speed(S) & S > X.
        !start.
        @lbl +!start : fast(0.1) & not busy <- .print("go"); !!next; ?fast(Y); -+count(Y + 1).
        -!start <- true.
        +?q(X) <- X = 1.
        """
    )
    assert [str(b) for b in prog.beliefs] == ["speed(0.4)", "~raining"]
    assert len(prog.rules) == 1 and len(prog.goals) == 1
    plan = prog.plans[0]
    assert plan.label == "lbl"
    assert [s.kind for s in plan.body] == ["ia", "achieve_nf", "test", "replace"]
    assert [str(p.trigger) for p in prog.plans] == ["+!start", "-!start", "+?q(X)"]
    assert prog.plans[1].body == ()  # `true` is an empty body, as in Jason


def test_lists_with_tails_and_arithmetic():
    lit = parse_literal("f([1, 2 | T], -3, 2 ** 3)")
    lst, neg, power = lit.args
    assert isinstance(lst, ListTerm) and lst.items == (1.0, 2.0) and lst.tail.name == "T"
    assert neg == -3.0 and power == 8.0


def test_control_flow_bodies():
    prog = parse("+!g <- if (X > 1) { a } elif (X < 0) { b } else { c }; for (.range(I, 1, 3)) "
                 "{ d(I) } while (x) { e }.")
    kinds = [s.kind for s in prog.plans[0].body]
    assert kinds == ["if", "for", "while"]
    assert len(prog.plans[0].body[0].branches) == 2
    assert isinstance(prog.plans[0].body[0].branches[0][0], Rel)


@pytest.mark.parametrize(
    ("source", "line", "col", "expected"),
    [
        ("a(1).\nb(2\n", 3, 1, "')' or ','"),
        ("+!g <- .print(\"x\")", 1, 19, "'.' at the end of the plan"),
        ("a(1).\n+!g : <- x.", 2, 7, "expected a term"),
        ("p(X) :- q(X)", 1, 13, "'.' at the end of the rule"),
        ('a("open).', 1, 3, "unterminated string"),
        ("a(1) # b.", 1, 6, "unexpected character"),
    ],
)
def test_syntax_errors_name_file_line_column(source, line, col, expected):
    with pytest.raises(AgentSyntaxError) as err:
        parse(source, "bad.asl")
    assert (err.value.file, err.value.line, err.value.col) == ("bad.asl", line, col)
    assert expected in str(err.value)
    assert str(err.value).startswith(f"bad.asl:{line}:{col}:")


def test_unknown_internal_action_is_reported_at_load():
    with pytest.raises(UnknownInternalAction, match=r"prog.asl:2:8: unknown internal action .nope"):
        Agent(parse("+!a <- .print(1).\n+!b <- .nope(1).", "prog.asl"))


def test_host_internal_actions_are_known_at_load():
    program = parse("+!b <- .beep(1).", "prog.asl")
    with pytest.raises(UnknownInternalAction, match=r"prog.asl:1:8: unknown internal action"):
        Agent(program)
    beep = lambda *a: True  # noqa: E731
    assert Agent(program, internal_actions={"beep": beep}).internal_actions["beep"] is beep
