"""Tokens of the Jason dialect of AgentSpeak, with line and column of each."""

from __future__ import annotations

import re
from dataclasses import dataclass


class AgentSyntaxError(Exception):
    """A syntax error, naming file, line and column and what was expected."""

    def __init__(self, file: str, line: int, col: int, message: str):
        super().__init__(f"{file}:{line}:{col}: {message}")
        self.file = file
        self.line = line
        self.col = col
        self.message = message


@dataclass(frozen=True, slots=True)
class Token:
    kind: str  # atom, var, number, string, ia (internal action name), op, end (clause '.'), eof
    text: str
    line: int
    col: int


_TOKEN = re.compile(
    r"""
    (?P<ws>[ \t\r\n]+)
  | (?P<line_comment>//[^\n]*)
  | (?P<block_comment>/\*.*?\*/)
  | (?P<number>\d+\.\d+(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+|\d+)
  | (?P<string>"(?:[^"\\\n]|\\.)*")
  | (?P<name>[a-z][A-Za-z0-9_]*(?:\.[a-z][A-Za-z0-9_]*)*)
  | (?P<var>[A-Z_][A-Za-z0-9_]*)
  | (?P<ia>\.[a-z][A-Za-z0-9_]*(?:\.[a-z][A-Za-z0-9_]*)*)
  | (?P<op>:-|<-|-\+|!!|\\==|==|=\.\.|<=|>=|\*\*|[-+*/<>=!?~&|:;,()\[\]{}@.^])
    """,
    re.VERBOSE | re.DOTALL,
)

# After these tokens a '.' ends a clause; elsewhere '.name' starts an internal action.
_ENDS_TERM = {"atom", "var", "number", "string"}
_CLOSERS = {")", "]", "}"}
_WORD_OPS = {"div", "mod", "not", "if", "elif", "else", "while", "for"}


def tokenize(text: str, file: str = "<string>") -> list[Token]:
    """Splits `text` into tokens; raises AgentSyntaxError on a character it cannot read."""
    tokens: list[Token] = []
    pos, line, line_start = 0, 1, 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        col = pos - line_start + 1
        if m is None:
            if text.startswith("/*", pos):
                raise AgentSyntaxError(file, line, col, "unterminated comment")
            if text[pos] == '"':
                raise AgentSyntaxError(file, line, col, "unterminated string")
            raise AgentSyntaxError(file, line, col, f"unexpected character {text[pos]!r}")
        kind = m.lastgroup
        lexeme = m.group()
        if kind == "ia" and _previous_ends_term(tokens):
            kind, lexeme = "op", "."
            m_end = pos + 1
        else:
            m_end = m.end()
        if kind not in ("ws", "line_comment", "block_comment"):
            tokens.append(_make_token(kind, lexeme, line, col))
        newlines = text.count("\n", pos, m_end)
        if newlines:
            line += newlines
            line_start = text.rfind("\n", pos, m_end) + 1
        pos = m_end
    col = pos - line_start + 1
    tokens.append(Token("eof", "", line, col))
    return tokens


def _previous_ends_term(tokens: list[Token]) -> bool:
    if not tokens:
        return False
    last = tokens[-1]
    if last.kind == "atom" and last.text in _WORD_OPS:
        return False
    return last.kind in _ENDS_TERM or (last.kind == "op" and last.text in _CLOSERS)


def _make_token(kind: str, lexeme: str, line: int, col: int) -> Token:
    if kind == "name":
        return Token("atom", lexeme, line, col)
    if kind == "op" and lexeme == ".":
        return Token("end", ".", line, col)
    return Token(kind, lexeme, line, col)
