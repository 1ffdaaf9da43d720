"""How a value the user gave is shown back in a message: cut to a length, escaped (design
section 12)."""

from __future__ import annotations

from typing import Any

__all__ = ["ECHO_LIMIT", "cut", "cut_middle", "echo", "echo_path", "printable"]

ECHO_LIMIT = 80
"""At most this many characters of a refused value are echoed in a message."""


def echo(value: Any, limit: int = ECHO_LIMIT) -> str:
    """The repr of ``value`` for a message, cut to ``limit`` characters.

    A whole number too long to print (Python refuses over 4,300 digits) is named by its length,
    and a list nested too deep to print is named as such: a refusal never fails while it is made
    (design section 12: a refusal names the key, the value and the allowed range).
    """
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 256:
        if value.bit_length() < 14000:
            return f"a {len(str(abs(value)))}-digit integer"
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    try:
        text = repr(value)
    except (RecursionError, ValueError):
        return "a value nested too deep to print"
    return text if len(text) <= limit else text[: limit - 1] + "…"


def cut(text: str, limit: int = ECHO_LIMIT) -> str:
    """``text`` cut to ``limit`` characters, its control characters escaped (a key named in a
    message; design section 12: a refusal echoes at most about 80 characters)."""
    text = printable(text)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def cut_middle(text: str, limit: int = ECHO_LIMIT) -> str:
    """``text`` cut to ``limit`` characters in its middle, keeping its start and the longer part
    of its end (a path keeps its file name; design section 12: a refusal echoes at most about
    80 characters)."""
    if len(text) <= limit:
        return text
    head = (limit - 1) // 3
    return text[:head] + "…" + text[len(text) - (limit - 1 - head) :]


def echo_path(path: str, limit: int = ECHO_LIMIT) -> str:
    """The repr of ``path`` for a message, cut in its middle to ``limit`` characters
    (:func:`cut_middle`; design section 12)."""
    return cut_middle(repr(str(path)), limit)


def printable(text: str) -> str:
    """``text`` with every character that is not printable escaped (``\x1b``, ``\u202e``), so
    that a message echoing what a user or a file gave cannot move the cursor, set the
    terminal's title or reorder the line (design section 12: a refusal echoes the value)."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in text)
