"""The parsed form of an AgentSpeak program: formulas, plan bodies, plans, rules.

Every node that can fail at run time carries its source location, so that warnings name
the file, line and column.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True, slots=True)
class Loc:
    """A place in a source file."""

    file: str
    line: int
    col: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


@dataclass(frozen=True, slots=True)
class Rel:
    """A relational formula: `a < b`, `a == b`, `a = b` (unification), `a =.. l`."""

    op: str
    left: object
    right: object


@dataclass(frozen=True, slots=True)
class And:
    left: object
    right: object


@dataclass(frozen=True, slots=True)
class Or:
    left: object
    right: object


@dataclass(frozen=True, slots=True)
class Not:
    arg: object


@dataclass(frozen=True, slots=True)
class IACall:
    """An internal action `.name(args)`, in a context or a plan body."""

    name: str
    args: tuple
    loc: Loc


@dataclass(frozen=True, slots=True)
class Step:
    """One formula of a plan body.

    kind: achieve (`!g`), achieve_nf (`!!g`), test (`?f`), add (`+b`), add_end (`+>b`),
    delete (`-b`), replace (`-+b`), action (environment action), ia (internal action),
    expr (a relational formula used as a constraint, e.g. `X = Y + 1`), if, while, for.
    """

    kind: str
    term: object
    loc: Loc
    branches: tuple = ()  # if: ((condition, body), ...); while/for: ((condition, body),)
    orelse: tuple = ()


@dataclass(frozen=True, slots=True)
class Trigger:
    """`+b`, `-b`, `+!g`, `-!g`, `+?g`, `-?g`: op is '+' or '-', kind belief|achieve|test."""

    op: str
    kind: str
    literal: object

    def __str__(self) -> str:
        from .terms import term_str

        mark = {"belief": "", "achieve": "!", "test": "?"}[self.kind]
        return f"{self.op}{mark}{term_str(self.literal)}"


@dataclass(slots=True, eq=False)
class Plan:
    """`@label trigger : context <- body.`"""

    label: str | None
    trigger: Trigger
    context: object | None
    body: tuple
    loc: Loc
    index: int = 0  # position in the source, for stable ordering

    def name(self) -> str:
        """The label, or the trigger and the line where the plan starts."""
        return self.label or f"{self.trigger} (line {self.loc.line})"


@dataclass(frozen=True, slots=True)
class Rule:
    """`head :- body.`"""

    head: object
    body: object
    loc: Loc


@dataclass(slots=True)
class Program:
    """Everything a source file declares, in source order."""

    source: str
    beliefs: list = field(default_factory=list)
    rules: list = field(default_factory=list)
    goals: list = field(default_factory=list)
    plans: list = field(default_factory=list)
