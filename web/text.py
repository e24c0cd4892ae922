"""User text made safe to show: HTML-escaped, with control and bidirectional characters visible.

Names and notes come from people and robots: a right-to-left override or a stray control
character would reorder or hide what the page shows around it. Each one is shown as its code
point instead (`⟨U+202E⟩`), and the text sits in a `<bdi>` so its direction stays its own.
"""

from __future__ import annotations

import unicodedata

from markupsafe import Markup, escape

# Categories shown as code points: controls, format characters (bidi marks, zero widths),
# separators other than a plain space, surrogates and unassigned code points.
HIDDEN_CATEGORIES = {"Cc", "Cf", "Zl", "Zp", "Cs", "Co", "Cn"}


def visible(text: object) -> str:
    """The text with each hidden character replaced by its code point, e.g. `⟨U+202E⟩`."""
    return "".join(
        f"⟨U+{ord(ch):04X}⟩" if unicodedata.category(ch) in HIDDEN_CATEGORIES else ch
        for ch in str(text)
    )


def user_text(text: object) -> Markup:
    """Escaped, visible text in a `<bdi>`: the filter every template uses for outside text."""
    if text is None or text == "":
        return Markup("")
    return Markup("<bdi>{}</bdi>").format(escape(visible(text)))


def event_value(value: object) -> str:
    """A value of an event's data as a person reads it: lists joined, yes/no, pairs."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, list):
        return " → ".join(map(event_value, value))
    if isinstance(value, dict):
        return ", ".join(f"{k} {event_value(v)}" for k, v in value.items())
    return str(value)
