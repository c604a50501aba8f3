"""Scheme specs: a registered scheme plus options for what is not observation itself.

    active                                    the scheme as registered
    active:admission=paper                    Algorithm 4 as written
    active:on_the_way=false,max_detour_s=10   other opportunistic settings
    reactive:replan_missing=true,negative_knowledge=true
                                              a baseline planning as active does

Each option overrides one setting of the scheme (or of the scenario's scheduling), so that a
comparison can isolate observation from planning. An unknown option or a value of the wrong
type is an error that says what was expected.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, fields
from typing import Any

from activeobs.core.errors import ActiveObsError
from activeobs.schemes.base import Admission, ObservationScheme

_SLUG = re.compile(r"[^A-Za-z0-9_.-]+")


@dataclass(frozen=True)
class SchemeOptions:
    """None leaves the scheme's (or the scenario's) own value."""

    replan_missing: bool | None = None  # replan at once while an object is missing
    negative_knowledge: bool | None = None  # searches skip places recently seen without it
    on_the_way: bool | None = None  # observations may interrupt a navigation
    max_detour_s: float | None = None  # the most an on-the-way observation may add
    admission: Admission | None = None  # paper | deadline-safe

    def apply(self, scheme: ObservationScheme) -> None:
        if self.replan_missing is not None:
            scheme.replans_while_object_missing = self.replan_missing
        if self.negative_knowledge is not None:
            scheme.uses_negative_knowledge = self.negative_knowledge
        if self.on_the_way is not None:
            scheme.opportunistic = self.on_the_way
        if self.max_detour_s is not None:
            scheme.max_detour_s = self.max_detour_s
        if self.admission is not None:
            scheme.admission = self.admission

    def items(self) -> list[tuple[str, str]]:
        """The options that are set, sorted by name, as spec text."""
        out = []
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None:
                continue
            if isinstance(value, bool):
                text = str(value).lower()
            elif isinstance(value, Admission):
                text = str(value)
            else:
                text = f"{value:g}"
            out.append((f.name, text))
        return sorted(out)


def _bool(key: str, text: str) -> bool:
    if text in ("true", "false"):
        return text == "true"
    raise ActiveObsError(f"scheme option {key}={text!r}: expected true or false")


def _seconds(key: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0.0):
        raise ActiveObsError(f"scheme option {key}={text!r}: expected seconds >= 0")
    return value


def _admission(key: str, text: str) -> Admission:
    try:
        return Admission(text)
    except ValueError:
        known = ", ".join(a.value for a in Admission)
        raise ActiveObsError(f"scheme option {key}={text!r}: expected one of {known}") from None


_PARSERS: dict[str, Any] = {
    "replan_missing": _bool,
    "negative_knowledge": _bool,
    "on_the_way": _bool,
    "max_detour_s": _seconds,
    "admission": _admission,
}


def parse_spec(spec: str) -> tuple[str, SchemeOptions]:
    """`name[:key=value,...]` -> the scheme's name and its options."""
    name, _, rest = spec.strip().partition(":")
    values: dict[str, Any] = {}
    for part in filter(None, (p.strip() for p in rest.split(","))):
        key, eq, text = part.partition("=")
        key, text = key.strip(), text.strip()
        if not eq or not key:
            raise ActiveObsError(f"scheme spec {spec!r}: {part!r} is not key=value")
        parser = _PARSERS.get(key)
        if parser is None:
            known = ", ".join(_PARSERS)
            raise ActiveObsError(f"scheme spec {spec!r}: unknown option {key!r}; known: {known}")
        if key in values:
            raise ActiveObsError(f"scheme spec {spec!r}: option {key!r} given twice")
        values[key] = parser(key, text)
    if not name:
        raise ActiveObsError(f"scheme spec {spec!r}: expected a scheme name before ':'")
    return name, SchemeOptions(**values)


def canonical_spec(name: str, options: SchemeOptions) -> str:
    """One spelling per meaning: options sorted, values normalised."""
    items = options.items()
    if not items:
        return name
    return f"{name}:{','.join(f'{k}={v}' for k, v in items)}"


def spec_slug(spec: str) -> str:
    """A file-name-safe form of a spec (result and trace files are named after it)."""
    return _SLUG.sub("_", spec)
