"""Words that agree with a count: "1 input", "2 inputs"; "1 does not", "3 do not".

Messages and reports that state a count say it with :func:`numbered` (the number and its noun)
or :func:`agree` (the verb or noun alone), never with a plural fixed in the text.
"""

from __future__ import annotations

__all__ = ["agree", "numbered"]


def agree(n: int, one: str, many: str) -> str:
    """``one`` when ``n`` is 1, else ``many`` (a noun or a verb that follows the count ``n``), in
    the messages of design section 12 and the reports of design section 11."""
    return one if n == 1 else many


def numbered(n: int, one: str, many: str | None = None) -> str:
    """``n`` and its noun: ``numbered(1, "input")`` is "1 input", ``numbered(2, "input")`` is
    "2 inputs"; ``many`` gives an irregular plural (default: ``one`` + "s"). Design section 12:
    a message states its counts as a person reads them."""
    return f"{n} {agree(n, one, many if many is not None else one + 's')}"
