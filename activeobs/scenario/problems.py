"""One problem found in a scenario file, located by its field path.

A field path is the tuple of mapping keys and sequence indices that leads to the value, written
as `world.furniture[3].center` for people and kept as `("world", "furniture", 3, "center")` for
looking up line numbers.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

Loc = tuple[str | int, ...]


@dataclass(frozen=True)
class Problem:
    """What is wrong (`message`) and where (`loc`, empty for the whole file)."""

    loc: Loc
    message: str


MAX_PART_CHARS = 60
MAX_LISTED_CHOICES = 30


def format_loc(loc: Sequence[str | int]) -> str:
    """`("books", 1, "place")` -> `books[1].place`; the empty path is the top level. An empty
    key reads `['']`, and a key longer than 60 characters is cut (a message stays short)."""
    text = ""
    for part in loc:
        if isinstance(part, int):
            text += f"[{part}]"
        elif part == "":
            text += "['']"
        else:
            if len(part) > MAX_PART_CHARS:
                part = part[: MAX_PART_CHARS - 3] + "..."
            text = f"{text}.{part}" if text else part
    return text or "(top level)"


def listing(names: Sequence[str]) -> str:
    """`names` joined by commas, the first 30 only when there are more (thousands of places:
    the line stays readable), or "none defined"."""
    if not names:
        return "none defined"
    listed = ", ".join(names[:MAX_LISTED_CHOICES])
    if len(names) > MAX_LISTED_CHOICES:
        listed += f", ... ({len(names)} in all)"
    return listed


def expected_one_of(given: str, choices: Iterable[str], *, what: str) -> str:
    """ "unknown place 'shelf_7' (expected one of: ...); did you mean 'shelf_1'?"."""
    options = list(dict.fromkeys(choices))  # unique, in the file's order
    listed = listing(options)
    message = f"unknown {what} {given!r} (expected one of: {listed})"
    return message + did_you_mean(given, options)


def did_you_mean(given: str, choices: Iterable[str]) -> str:
    """A "; did you mean 'x'?" suffix when some choice is close to `given`, else ""."""
    close = difflib.get_close_matches(given, list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""
