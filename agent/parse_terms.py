"""The term and formula half of the AgentSpeak parser: tokens, formulas, expressions, terms."""

from __future__ import annotations

from .ast import And, IACall, Loc, Not, Or, Rel
from .expr import BINARY, Arith, EvalError, Func
from .lexer import AgentSyntaxError, Token
from .terms import ListTerm, Literal, Var, atom

REL_OPS = {"==", "\\==", "<", "<=", ">", ">=", "=", "=.."}
ADD_OPS = {"+", "-"}
MUL_OPS = {"*", "/", "div", "mod"}


class TermParser:
    """Token handling and the grammar of formulas and terms (shared by clauses and percepts)."""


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
        try:
            return BINARY[op](left, right)
        except (EvalError, OverflowError):
            pass  # e.g. 1 / 0: left for run time, where it fails its intention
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
