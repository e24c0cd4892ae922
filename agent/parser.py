"""A recursive-descent parser for the Jason dialect of AgentSpeak.

`parse(text, file)` returns a `Program`; a syntax error raises `AgentSyntaxError` naming
file, line and column and what was expected there.
"""

from __future__ import annotations

from .ast import Loc, Plan, Program, Rel, Rule, Step, Trigger
from .lexer import tokenize
from .parse_terms import TermParser
from .terms import Literal, Var

_SIMPLE_STEPS = {"!!": "achieve_nf", "!": "achieve", "-+": "replace", "+": "add", "-": "delete"}


def parse(text: str, file: str = "<string>") -> Program:
    """Parses a whole agent program."""
    return Parser(tokenize(text, file), file).program()


def parse_literal(text: str) -> Literal:
    """Parses one literal, e.g. a percept `facingWall(0.4,1.2)`."""
    p = Parser(tokenize(text, "<percept>"), "<percept>")
    lit = p.literal()
    p.expect_kind("eof", "end of the literal")
    return lit


class Parser(TermParser):
    """Parses tokens into a Program; one instance per source file."""

    # ---- clauses ---------------------------------------------------------------------------
    def program(self) -> Program:
        prog = Program(self.file)
        while self.peek().kind != "eof":
            self.vars = {}
            self.clause(prog)
        for i, plan in enumerate(prog.plans):
            plan.index = i
        return prog

    def clause(self, prog: Program) -> None:
        tok = self.peek()
        if tok.kind == "op" and tok.text in ("+", "-", "@", "-+"):
            prog.plans.append(self.plan())
        elif tok.kind == "op" and tok.text == "!":
            self.next()
            prog.goals.append(self.literal())
            self.expect_kind("end", "'.' after the initial goal")
        elif tok.kind == "op" and tok.text == "{":
            self.error("directives are not supported")
        else:
            self.belief_or_rule(prog)

    def belief_or_rule(self, prog: Program) -> None:
        start = self.peek()
        if start.kind not in ("atom", "op") or (start.kind == "op" and start.text != "~"):
            self.error("expected a belief, a rule, an initial goal '!g' or a plan")
        head = self.literal()
        if self.accept(":-"):
            body = self.formula()
            self.expect_kind("end", "'.' at the end of the rule")
            prog.rules.append(Rule(head, body, self.loc(start)))
            return
        self.expect_kind("end", "'.' after the belief (or ':-' for a rule)")
        prog.beliefs.append(head)

    def plan(self) -> Plan:
        start = self.peek()
        label = None
        if self.accept("@"):
            label = self.literal().functor
        trigger = self.trigger()
        context = None
        if self.accept(":"):
            context = self.formula()
        body: tuple = ()
        if self.accept("<-"):
            body = self.body(("end",))
        self.expect_kind("end", "'.' at the end of the plan")
        return Plan(label, trigger, context, body, self.loc(start))

    def trigger(self) -> Trigger:
        tok = self.peek()
        if tok.text == "-+" and tok.kind == "op":
            self.error("expected '+' or '-' to start a plan")
        if not (self.accept("+") or self.accept("-")):
            self.error("expected '+' or '-' to start a plan's trigger")
        op = tok.text
        kind = "belief"
        if self.accept("!"):
            kind = "achieve"
        elif self.accept("?"):
            kind = "test"
        return Trigger(op, kind, self.literal())

    # ---- plan bodies -----------------------------------------------------------------------
    def body(self, closers: tuple) -> tuple:
        steps: list[Step] = []
        while True:
            step = self.step()
            if step is not None:
                steps.append(step)
            if self.accept(";"):
                if self._at_close(closers):
                    break
                continue
            if steps and steps[-1].kind in ("if", "while", "for") and not self._at_close(closers):
                continue  # '}' may be followed by the next step without ';'
            break
        return tuple(steps)

    def _at_close(self, closers: tuple) -> bool:
        tok = self.peek()
        return tok.kind in closers or (tok.kind == "op" and tok.text in closers)

    def step(self) -> Step | None:
        tok = self.peek()
        loc = self.loc(tok)
        if tok.kind == "op":
            simple = _SIMPLE_STEPS
            if tok.text in simple:
                self.next()
                kind = simple[tok.text]
                if kind == "add" and self.accept(">"):
                    kind = "add_end"
                return Step(kind, self.literal_or_var(), loc)
            if tok.text == "?":
                self.next()
                return Step("test", self.formula_primary(), loc)
        if tok.kind == "atom" and tok.text in ("if", "while", "for") and self.peek(1).text == "(":
            return self.control(tok.text, loc)
        if tok.kind == "ia":
            return Step("ia", self.internal_action(), loc)
        f = self.rel_formula()
        if isinstance(f, Rel):
            return Step("expr", f, loc)
        if isinstance(f, Literal):
            if f.functor == "true" and not f.args:
                return None
            return Step("action", f, loc)
        if isinstance(f, Var):
            return Step("action", f, loc)
        self.error("expected a plan body formula", tok)

    def control(self, word: str, loc: Loc) -> Step:
        self.next()
        branches = [(self.paren_formula(), self.block())]
        orelse: tuple = ()
        if word == "if":
            while self.accept("elif"):
                branches.append((self.paren_formula(), self.block()))
            if self.accept("else"):
                orelse = self.block()
        return Step(word, None, loc, tuple(branches), orelse)

    def paren_formula(self):
        self.expect("(", "'(' before the condition")
        f = self.formula()
        self.expect(")", "')' after the condition")
        return f

    def block(self) -> tuple:
        self.expect("{", "'{' to open the block")
        if self.accept("}"):
            return ()
        steps = self.body(("}",))
        self.expect("}", "'}' to close the block, or ';' between formulas")
        return steps
