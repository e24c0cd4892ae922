"""A recursive-descent parser for the Jason dialect of AgentSpeak.

`parse(text, file)` returns a `Program`; a syntax error raises `AgentSyntaxError` naming
file, line and column and what was expected there.
"""

from __future__ import annotations

from .ast import And, IACall, Loc, Not, Or, Plan, Program, Rel, Rule, Step, Trigger
from .expr import Arith, Func
from .lexer import AgentSyntaxError, Token, tokenize
from .terms import ListTerm, Literal, Var, atom

REL_OPS = {"==", "\\==", "<", "<=", ">", ">=", "=", "=.."}
ADD_OPS = {"+", "-"}
MUL_OPS = {"*", "/", "div", "mod"}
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


class Parser:
    """Parses tokens into a Program; one instance per source file."""

    def __init__(self, tokens: list[Token], file: str):
        self.tokens = tokens
        self.pos = 0
        self.file = file
        self.vars: dict[str, Var] = {}

    # ---- token helpers -------------------------------------------------------------------
    def peek(self, offset: int = 0) -> Token:
        return self.tokens[min(self.pos + offset, len(self.tokens) - 1)]

    def next(self) -> Token:
        tok = self.tokens[self.pos]
        self.pos += 1
        return tok

    def at(self, text: str, kinds=("op", "atom")) -> bool:
        tok = self.peek()
        return tok.text == text and tok.kind in kinds

    def accept(self, text: str) -> bool:
        if self.at(text):
            self.pos += 1
            return True
        return False

    def expect(self, text: str, what: str | None = None) -> Token:
        if not self.at(text):
            self.error(f"expected {what or repr(text)}")
        return self.next()

    def expect_kind(self, kind: str, what: str) -> Token:
        if self.peek().kind != kind:
            self.error(f"expected {what}")
        return self.next()

    def error(self, message: str, tok: Token | None = None):
        tok = tok or self.peek()
        found = "end of file" if tok.kind == "eof" else repr(tok.text)
        raise AgentSyntaxError(self.file, tok.line, tok.col, f"{message}, found {found}")

    def loc(self, tok: Token | None = None) -> Loc:
        tok = tok or self.peek()
        return Loc(self.file, tok.line, tok.col)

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

    # ---- formulas --------------------------------------------------------------------------
    def formula(self):
        left = self.conjunction()
        while self.accept("|"):
            left = Or(left, self.conjunction())
        return left

    def conjunction(self):
        left = self.negation()
        while self.accept("&"):
            left = And(left, self.negation())
        return left

    def negation(self):
        if self.at("not", ("atom",)):
            self.next()
            return Not(self.negation())
        return self.rel_formula()

    def rel_formula(self):
        left = self.expression()
        tok = self.peek()
        if tok.kind == "op" and tok.text in REL_OPS:
            self.next()
            return Rel(tok.text, left, self.expression())
        return left

    def formula_primary(self):
        if self.at("("):
            self.next()
            f = self.formula()
            self.expect(")")
            return f
        return self.literal_or_var()

    # ---- arithmetic and terms --------------------------------------------------------------
    def expression(self):
        left = self.product()
        while self.peek().kind == "op" and self.peek().text in ADD_OPS:
            op = self.next().text
            left = _fold(op, left, self.product())
        return left

    def product(self):
        left = self.power()
        while self.peek().text in MUL_OPS and self.peek().kind in ("op", "atom"):
            op = self.next().text
            left = _fold(op, left, self.power())
        return left

    def power(self):
        base = self.unary()
        if self.accept("**"):
            return _fold("**", base, self.power())
        return base

    def unary(self):
        if self.at("-", ("op",)):
            self.next()
            operand = self.unary()
            return -operand if type(operand) is float else Arith("neg", operand)
        if self.at("+", ("op",)):
            self.next()
            return self.unary()
        return self.primary()

    def primary(self):
        tok = self.peek()
        if tok.kind == "number":
            self.next()
            return float(tok.text)
        if tok.kind == "string":
            self.next()
            return _unescape(tok.text[1:-1])
        if tok.kind == "var":
            return self.variable()
        if tok.kind == "ia":
            return self.internal_action()
        if tok.kind == "op" and tok.text == "[":
            return self.list_term()
        if tok.kind == "op" and tok.text == "(":
            self.next()
            inner = self.formula()
            self.expect(")", "')'")
            return inner
        if tok.kind == "atom" or (tok.kind == "op" and tok.text == "~"):
            return self.literal()
        self.error("expected a term")

    def variable(self) -> Var:
        tok = self.next()
        if tok.text == "_":
            return Var("_", True)
        v = self.vars.get(tok.text)
        if v is None:
            v = self.vars[tok.text] = Var(tok.text, tok.text.startswith("_"))
        return v

    def literal_or_var(self):
        if self.peek().kind == "var":
            return self.variable()
        return self.literal()

    def literal(self):
        neg = self.accept("~")
        tok = self.peek()
        if tok.kind != "atom":
            self.error("expected a literal (a name starting with a lower-case letter)")
        self.next()
        args: tuple = ()
        if self.at("(", ("op",)):
            args = self.arguments()
        if "." in tok.text and not neg:
            return Func(tok.text, args)
        annots: tuple = ()
        if self.at("[", ("op",)):
            annots = self.list_term().items
        if not args and not annots and not neg:
            return atom(tok.text)
        return Literal(tok.text, args, annots, neg)

    def arguments(self) -> tuple:
        self.expect("(")
        if self.at(")"):
            self.error("expected an argument")
        args = [self.formula()]
        while self.accept(","):
            args.append(self.formula())
        self.expect(")", "')' or ',' in the argument list")
        return tuple(args)

    def internal_action(self) -> IACall:
        tok = self.next()
        args: tuple = ()
        if self.at("(", ("op",)):
            args = self.arguments()
        return IACall(tok.text[1:], args, self.loc(tok))

    def list_term(self) -> ListTerm:
        self.expect("[")
        if self.accept("]"):
            return ListTerm(())
        items = [self.conjunction()]  # not formula(): '|' separates the tail
        while self.accept(","):
            items.append(self.conjunction())
        tail = None
        if self.accept("|"):
            tail = self.literal_or_var() if self.peek().kind == "var" else self.list_term()
        self.expect("]", "']' or ',' in the list")
        return ListTerm(tuple(items), tail)


def _fold(op: str, left, right):
    """Builds an arithmetic node, computing it at once when both sides are numbers."""
    if type(left) is float and type(right) is float:
        from .expr import BINARY

        return BINARY[op](left, right)
    return Arith(op, left, right)


def _unescape(s: str) -> str:
    if "\\" not in s:
        return s
    out, i = [], 0
    escapes = {"n": "\n", "t": "\t", '"': '"', "\\": "\\", "r": "\r"}
    while i < len(s):
        if s[i] == "\\" and i + 1 < len(s):
            out.append(escapes.get(s[i + 1], s[i + 1]))
            i += 2
        else:
            out.append(s[i])
            i += 1
    return "".join(out)
