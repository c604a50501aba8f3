"""Pydantic validation errors rewritten as one short problem per error, in the file's terms.

Pydantic's own text names its internal types and links to its website; a scenario author wants
"objects[1].at: required key 'at' is missing" or "unknown key 'a' (expected one of: ...); did you
mean 'at'?".
"""

from __future__ import annotations

import math
import re
import types
from collections.abc import Sequence
from typing import Annotated, Any, Union, get_args, get_origin

from pydantic import BaseModel
from pydantic_core import ErrorDetails

from activeobs.scenario.problems import Loc, Problem, did_you_mean
from activeobs.scenario.schema import FACT_PATTERN, NAME_PATTERN

_QUOTED = re.compile(r"'([^']*)'")
_MAX_INPUT_CHARS = 60


def translate_errors(errors: Sequence[ErrorDetails], root: type[BaseModel]) -> list[Problem]:
    """One Problem per pydantic error, located by the data path (aliases, as in the file)."""
    return [_translate(error, root) for error in errors]


def model_keys(model: type[BaseModel]) -> list[str]:
    """The keys a mapping for `model` may have, as written in a file (aliases first)."""
    return [info.alias or name for name, info in model.model_fields.items()]


def model_at(root: type[BaseModel], loc: Loc) -> type[BaseModel] | None:
    """The model class that validates the mapping at `loc`, if `loc` leads to one."""
    return _as_model(_annotation_at(root, loc))


def _annotation_at(root: type[BaseModel], loc: Loc) -> object | None:
    annotation: object | None = root
    for part in loc:
        annotation = _child_annotation(annotation, part)
        if annotation is None:
            return None
    return annotation


def _fixed_length(annotation: object | None) -> int | None:
    """N for tuple[X, Y, ...N types], None for anything else."""
    annotation = _strip(annotation)
    args = get_args(annotation)
    if get_origin(annotation) is tuple and not (len(args) == 2 and args[1] is Ellipsis):
        return len(args)
    return None


def _child_annotation(annotation: object, part: str | int) -> object | None:
    annotation = _strip(annotation)
    model = _as_model(annotation)
    if model is not None:
        if not isinstance(part, str):
            return None
        for name, info in model.model_fields.items():
            if part in (name, info.alias):
                return info.annotation
        return None
    origin = get_origin(annotation)
    args: tuple[object, ...] = get_args(annotation)
    if origin in (tuple, list) and isinstance(part, int) and args:
        if origin is tuple and not (len(args) == 2 and args[1] is Ellipsis):
            return args[part] if 0 <= part < len(args) else None
        return args[0]
    if origin is dict and len(args) == 2:
        return args[1]
    return None


def _strip(annotation: object) -> object:
    """Remove Annotated[...] and the None of an optional."""
    while True:
        origin = get_origin(annotation)
        if origin is Annotated:
            annotation = get_args(annotation)[0]
        elif origin in (Union, types.UnionType):
            members = [a for a in get_args(annotation) if a is not type(None)]
            if len(members) != 1:
                return annotation
            annotation = members[0]
        else:
            return annotation


def _as_model(annotation: object) -> type[BaseModel] | None:
    stripped = _strip(annotation)
    if isinstance(stripped, type) and issubclass(stripped, BaseModel):
        return stripped
    return None


_NUMBER = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*$")
_QUOTED_NUMBER_HINT = " (a quoted number is text: write it without quotes)"
_FLOW_HINT = (
    '; inside [...] or {...} a comma ends a plain value: quote the fact, "on(book_1, shelf_1)"'
)


def _show(value: object, *, trim_floats: bool = True) -> str:
    """A value as the author would have written it, shortened. `trim_floats` writes 3.0 as 3
    (a bound, 'expected a number >= 0'); a whole-number error must show the 3.0 it refuses."""
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif value is None:
        text = "null"
    elif isinstance(value, float) and not math.isfinite(value):
        text = ".nan" if math.isnan(value) else ("-.inf" if value < 0 else ".inf")  # as in YAML
    elif trim_floats and isinstance(value, float) and value.is_integer() and abs(value) < 1e16:
        text = str(int(value))
    else:
        text = repr(value)
    if len(text) > _MAX_INPUT_CHARS:
        text = text[: _MAX_INPUT_CHARS - 3] + "..."
    return text


def _kind_of(value: object) -> str:
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list | tuple):
        return "a list"
    return _show(value)


def _translate(error: ErrorDetails, root: type[BaseModel]) -> Problem:
    kind = error["type"]
    is_key = bool(error["loc"]) and error["loc"][-1] == "[key]"
    loc: Loc = tuple(p for p in error["loc"] if p != "[key]")
    ctx: dict[str, Any] = dict(error.get("ctx") or {})
    given: object = error.get("input")
    got = f", got {_kind_of(given)}"

    if kind == "missing":
        if loc and isinstance(loc[-1], int):  # a short fixed-length list such as [x, y]
            length = _fixed_length(_annotation_at(root, loc[:-1]))
            count = f"{length} items" if length is not None else "more items"
            return Problem(loc[:-1], f"expected {count}, got {_kind_of(given)}")
        return Problem(loc, f"required key {loc[-1]!r} is missing" if loc else "missing")
    if kind == "extra_forbidden":
        return Problem(loc, _unknown_key(root, loc))
    if kind in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        op, key = {
            "greater_than": (">", "gt"),
            "greater_than_equal": (">=", "ge"),
            "less_than": ("<", "lt"),
            "less_than_equal": ("<=", "le"),
        }[kind]
        return Problem(loc, f"expected a number {op} {_show(ctx.get(key))}{got}")
    quoted = _QUOTED_NUMBER_HINT if isinstance(given, str) and _NUMBER.match(given) else ""
    if kind == "finite_number":
        return Problem(loc, f"expected a finite number{got}")
    if kind in ("float_parsing", "float_type"):
        return Problem(loc, f"expected a number{got}{quoted}")
    if kind in ("int_parsing", "int_type", "int_from_float"):
        shown = _show(given, trim_floats=False) if isinstance(given, float) else _kind_of(given)
        return Problem(loc, f"expected a whole number, got {shown}{quoted}")
    if kind in ("bool_parsing", "bool_type"):
        return Problem(loc, f"expected true or false{got}")
    if kind == "string_type":
        what = "a string key" if is_key else "a string"
        return Problem(loc, f"expected {what}{got}")
    if kind == "string_too_short":
        if ctx.get("min_length", 1) > 1:
            return Problem(loc, f"expected at least {ctx['min_length']} characters{got}")
        return Problem(loc, "expected a non-empty string")
    if kind == "string_too_long":
        return Problem(loc, f"expected at most {ctx.get('max_length')} characters{got}")
    if kind == "string_pattern_mismatch":
        if ctx.get("pattern") == NAME_PATTERN:
            return Problem(
                loc, f"expected a name (a letter, then letters, digits, '_' or '-'){got}"
            )
        if ctx.get("pattern") == FACT_PATTERN:
            # Unbalanced brackets: YAML cut a flow-style value at its comma.
            cut = isinstance(given, str) and given.count("(") != given.count(")")
            return Problem(
                loc, f"expected a fact such as on(book_1, shelf_1){got}{_FLOW_HINT if cut else ''}"
            )
        return Problem(loc, f"expected text matching {ctx.get('pattern')!r}{got}")
    if kind in ("enum", "literal_error"):
        choices = _QUOTED.findall(str(ctx.get("expected", "")))
        listed = ", ".join(choices)
        suffix = did_you_mean(given, choices) if isinstance(given, str) else ""
        return Problem(loc, f"expected one of: {listed}{got}{suffix}")
    if kind in ("tuple_type", "list_type"):
        return Problem(loc, f"expected a list{got}")
    if kind in ("too_short", "too_long"):
        return Problem(loc, _length(kind, ctx))
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        model = model_at(root, loc)
        keys = f" with keys: {', '.join(model_keys(model))}" if model is not None else ""
        return Problem(loc, f"expected a mapping{keys}{got}")
    # Anything else: pydantic's sentence, which never carries the URL.
    message = error["msg"]
    return Problem(loc, f"{message[:1].lower()}{message[1:]}{got}")


# Version 1 sections that version 2 renamed: someone used to version 1 writes them from habit.
_RENAMED: dict[Loc, dict[str, str]] = {
    (): {"books": "objects", "readers": "movers", "durations": "durations_s", "limits": "limits_s"},
    ("world",): {"furniture": "places"},
}


def _unknown_key(root: type[BaseModel], loc: Loc) -> str:
    key = str(loc[-1]) if loc else ""
    model = model_at(root, loc[:-1])
    if len(key) > _MAX_INPUT_CHARS:  # a huge key: no suggestion, and a short message
        shown = _show(key)
        return f"unknown key {shown}" + (
            f" (expected one of: {', '.join(model_keys(model))})" if model is not None else ""
        )
    if model is None:
        return f"unknown key {key!r}"
    keys = model_keys(model)
    renamed = _RENAMED.get(loc[:-1], {}).get(key)
    suffix = (
        f"; version 1's {key!r} is {renamed!r} in version 2"
        if renamed is not None
        else did_you_mean(key, keys)
    )
    return f"unknown key {key!r} (expected one of: {', '.join(keys)})" + suffix


def _length(kind: str, ctx: dict[str, Any]) -> str:
    actual = ctx.get("actual_length")
    if kind == "too_long":
        return f"expected at most {ctx.get('max_length')} items, got {actual}"
    return f"expected at least {ctx.get('min_length')} items, got {actual}"
