"""Ground facts such as at(item_2, rack_2)."""

from __future__ import annotations

import re

import msgspec

_FACT_RE = re.compile(r"^\s*([A-Za-z_][\w-]*)\s*\(\s*(.*?)\s*\)\s*$")


class Fact(msgspec.Struct, frozen=True, order=True):
    """A ground atom. Hashable and ordered, so sets of facts iterate deterministically."""

    predicate: str
    args: tuple[str, ...]

    def __str__(self) -> str:
        return f"{self.predicate}({', '.join(self.args)})"

    @classmethod
    def parse(cls, text: str) -> Fact:
        """Parse 'at(item_2, rack_2)'."""
        match = _FACT_RE.match(text)
        if match is None:
            raise ValueError(f"not a fact: {text!r}; expected predicate(arg, ...)")
        args = tuple(a.strip() for a in match.group(2).split(",") if a.strip())
        return cls(match.group(1), args)
