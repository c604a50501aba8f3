"""A mutation fuzzer for scenario files: what `validate` accepts must run to an outcome.

`mutants(seed, count)` derives scenario texts from the packaged scenarios with a seeded RNG: type
swaps, extreme numbers, NaN and infinities, deleted and duplicated entries, key typos, names
swapped between fields, huge strings, and edits of the text itself (a duplicated, deleted or cut
line, a stray character, an unknown or huge key). The same seed gives the same mutants.

`validate` classifies one mutant: rejected (every problem one line that names the file), an
unclear rejection (a problem over several lines, or not naming the file), accepted, or a
traceback (any other exception: a bug). `run` then runs an accepted one and classifies how it
ended: one of the run outcomes (activeobs.runtime.outcome), a traceback, or hung (it outlived a
wall-clock limit). `tests/hardening/test_fuzz.py` runs a few hundred with a fixed seed,
`benchmarks/bench_fuzz.py` a thousand or more.
"""

from __future__ import annotations

import contextlib
import copy
import math
import random
import re
import signal
import threading
import time
import traceback
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from enum import StrEnum
from functools import cache
from pathlib import Path
from typing import Any

from activeobs.core.errors import ScenarioError
from activeobs.scenario.loader import parse_scenario, resolve_scenario_path
from activeobs.scenario.schema import Scenario
from activeobs.scenario.yaml_io import dump_yaml, read_yaml

BASES = ("library", "warehouse", "hospital")


class Verdict(StrEnum):
    REJECTED = "rejected"  # refused, every problem one line naming the file
    UNCLEAR = "unclear"  # refused, but a problem is not one line naming the file
    ACCEPTED = "accepted"  # validated, not run (yet)
    SUCCEEDED = "succeeded"  # ran: every task done
    FAILED = "failed"  # ran: explained failures
    STALLED = "stalled"  # ran: the watchdog found no progress possible
    CAPPED = "capped"  # ran: stopped by the time cap
    CRASHED = "crashed"  # ran: an agent raised (recorded as the run's outcome)
    TRACEBACK = "traceback"  # an exception reached the caller, in validation or in the run
    HUNG = "hung"  # the run outlived its wall-clock limit

    @property
    def is_bug(self) -> bool:
        return self in (Verdict.UNCLEAR, Verdict.CRASHED, Verdict.TRACEBACK, Verdict.HUNG)


@dataclass(frozen=True)
class Mutant:
    index: int
    base: str  # the packaged scenario it comes from
    mutations: tuple[str, ...]  # what was done, for a person
    text: str

    @property
    def source(self) -> str:
        return f"mutant-{self.index}.yaml"


@dataclass(frozen=True)
class Result:
    mutant: Mutant
    verdict: Verdict
    detail: str  # the first problem, the run's reason, or the exception's last line
    scenario: Scenario | None = None
    seconds: float = 0.0


# --- making mutants -----------------------------------------------------------------------------

Path_ = tuple[str | int, ...]

_OTHER_TYPES: tuple[object, ...] = (
    "1.5",
    "0",
    "true",
    True,
    False,
    None,
    [],
    {},
    [1, 2],
    {"a": 1},
    3,
    2.5,
    "text",
    "",
)
_EXTREMES: tuple[float | int, ...] = (
    0,
    -1,
    0.0,
    -0.0,
    1e308,
    -1e308,
    1e-300,
    5e-324,
    2**63,
    -(2**63),
    10**30,
    1e9,
    1e6,
    1e-9,
    math.nan,
    math.inf,
    -math.inf,
)
# The edges of the schema's ranges, and just past them: many are accepted somewhere.
_EDGES: tuple[float | int, ...] = (
    1e-300,
    5e-324,
    0.01,
    0.05,
    0.1,
    0.999,
    1.0,
    1,
    5.0,
    10.0,
    64,
    65,
    1000,
    3600.0,
    86400.0,
    1e4,
    10001.0,
    1e7,
    1e9,
    360.0,
    720.0,
    -720.0,
    -1e4,
    2**32 - 1,
)
_FACTORS = (0.0, 0.5, 0.9, 1.1, 2.0, 10.0, -1.0, 100.0)
_HUGE_LENGTHS = (100, 10_000, 1_000_000, 5_000_000)
_HUGE = "hugestringplaceholder"
_HUGE_TEXT = re.compile(_HUGE + r"(\d+)")
_TEXT_EDITS = ("dup-line", "del-line", "cut", "char", "unknown-key", "huge-key")


@cache
def _base_text(name: str) -> str:
    return resolve_scenario_path(name).read_text(encoding="utf-8")


@cache
def _base_data(name: str) -> dict[str, Any]:
    data = read_yaml(_base_text(name), name).data
    assert isinstance(data, dict)
    return data


def base_dir() -> Path:
    """Where the packaged scenarios are: a mutant's relative paths mean the same there."""
    return resolve_scenario_path(BASES[0]).parent


def _paths(value: object, prefix: Path_ = ()) -> list[Path_]:
    found: list[Path_] = [prefix] if prefix else []
    if isinstance(value, dict):
        for key, item in value.items():
            found += _paths(item, (*prefix, key))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            found += _paths(item, (*prefix, index))
    return found


def _get(data: object, path: Path_) -> Any:
    for part in path:
        data = data[part]  # type: ignore[index]
    return data


def _set(data: object, path: Path_, value: object) -> None:
    _get(data, path[:-1])[path[-1]] = value


def _typo(rng: random.Random, key: str) -> str:
    if not key:
        return "x"
    i = rng.randrange(len(key))
    kind = rng.choice(("drop", "double", "swap", "case", "add"))
    if kind == "drop" and len(key) > 1:
        return key[:i] + key[i + 1 :]
    if kind == "swap" and i + 1 < len(key):
        return key[:i] + key[i + 1] + key[i] + key[i + 2 :]
    if kind == "case":
        return key[:i] + key[i].swapcase() + key[i + 1 :]
    if kind == "add":
        return key[:i] + rng.choice("aeiou_s") + key[i:]
    return key[:i] + key[i] + key[i:]


def _strings(value: object) -> list[str]:
    if isinstance(value, str):
        return [value]
    if isinstance(value, dict):
        return [s for v in value.values() for s in _strings(v)]
    if isinstance(value, list):
        return [s for v in value for s in _strings(v)]
    return []


def _mutate_data(rng: random.Random, data: dict[str, Any]) -> str:
    """Change `data` in place once; say what was done."""
    paths = _paths(data)
    if rng.random() < 0.5:  # a section first, so that small sections are hit too
        section = rng.choice(list(data))
        paths = [p for p in paths if p[0] == section] or paths
    path = rng.choice(paths)
    old = _get(data, path)
    parent = _get(data, path[:-1])
    where = ".".join(str(p) for p in path)
    kind = rng.choice(
        ("type", "extreme", "nudge", "nudge", "edge", "edge", "edge", "delete", "duplicate",
         "typo", "nan", "huge", "swap-name", "swap-name", "empty")
    )  # fmt: skip
    if kind == "nudge" and isinstance(old, int | float) and not isinstance(old, bool):
        factor = rng.choice(_FACTORS)
        new: object = old * factor
        if isinstance(old, int):
            new = int(old * factor)
        _set(data, path, new)
        return f"{where}: {old!r} -> {new!r}"
    if kind == "edge" and isinstance(old, int | float) and not isinstance(old, bool):
        new = rng.choice(_EDGES)
        _set(data, path, new)
        return f"{where}: {old!r} -> {new!r}"
    if kind == "extreme":
        new = rng.choice(_EXTREMES)
        _set(data, path, new)
        return f"{where}: {old!r} -> {new!r}"
    if kind == "nan":
        new = rng.choice((math.nan, math.inf, -math.inf))
        _set(data, path, new)
        return f"{where}: -> {new!r}"
    if kind == "delete":
        del parent[path[-1]]
        return f"{where}: deleted"
    if kind == "duplicate" and isinstance(parent, list):
        parent.insert(int(path[-1]), copy.deepcopy(old))
        return f"{where}: duplicated"
    if kind == "typo" and isinstance(parent, dict) and isinstance(path[-1], str):
        key = _typo(rng, path[-1])
        parent[key] = parent.pop(path[-1])
        return f"{where}: key renamed {key!r}"
    if kind == "huge":
        # A placeholder, made huge in the text: the pure-Python emitter is slow on huge strings.
        length = rng.choice(_HUGE_LENGTHS)
        _set(data, path, f"{_HUGE}{length}")
        return f"{where}: a string of {length} characters"
    if kind == "swap-name" and isinstance(old, str):
        others = [s for s in _strings(data) if s != old]
        if others:
            new = rng.choice(others)
            _set(data, path, new)
            return f"{where}: {old!r} -> {new!r}"
    if kind == "empty" and isinstance(old, list | dict):
        _set(data, path, type(old)())
        return f"{where}: emptied"
    new = rng.choice(_OTHER_TYPES)
    _set(data, path, copy.deepcopy(new))
    return f"{where}: {old!r} -> {new!r}"[:200]


def _mutate_text(rng: random.Random, text: str) -> tuple[str, str]:
    lines = text.splitlines(keepends=True)
    kind = rng.choice(_TEXT_EDITS)
    i = rng.randrange(len(lines))
    if kind == "dup-line":
        return "".join([*lines[: i + 1], lines[i], *lines[i + 1 :]]), f"line {i + 1} duplicated"
    if kind == "del-line":
        return "".join(lines[:i] + lines[i + 1 :]), f"line {i + 1} deleted"
    if kind == "cut":
        at = rng.randrange(len(text))
        return text[:at], f"cut after {at} characters"
    if kind == "char":
        at = rng.randrange(len(text))
        char = rng.choice(("\x00", "\x07", "\t", "{", "[", "'", '"', ":", "&", "*", "!", "é"))
        return text[:at] + char + text[at + 1 :], f"character {at} -> {char!r}"
    if kind == "unknown-key":
        indent = " " * rng.choice((0, 2, 4))
        return (
            "".join([*lines[:i], f"{indent}bogus_key: 1\n", *lines[i:]]),
            f"unknown key before line {i + 1}",
        )
    length = rng.choice(_HUGE_LENGTHS)
    return text + "\n" + "k" * length + ": 1\n", f"a key of {length} characters"


def mutants(seed: int, count: int, *, bases: Sequence[str] = BASES) -> Iterator[Mutant]:
    """`count` mutants of the packaged scenarios `bases`, the same ones for the same seed."""
    rng = random.Random(seed)
    for index in range(count):
        base = rng.choice(bases)
        if rng.random() < 0.2:
            text, what = _mutate_text(rng, _base_text(base))
            yield Mutant(index, base, (what,), text)
            continue
        data = copy.deepcopy(_base_data(base))
        done = tuple(_mutate_data(rng, data) for _ in range(rng.choice((1, 1, 1, 2, 3))))
        text = _HUGE_TEXT.sub(lambda m: "x" * int(m.group(1)), dump_yaml(data))
        yield Mutant(index, base, done, text)


# --- classifying them ---------------------------------------------------------------------------


def _last_line(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}".splitlines()[0][:300]


def validate(mutant: Mutant) -> Result:
    """Rejected, unclear, accepted or traceback; never raises (but for KeyboardInterrupt)."""
    start = time.perf_counter()
    try:
        scenario = parse_scenario(mutant.text, mutant.source, base_dir=base_dir())
    except ScenarioError as exc:
        took = time.perf_counter() - start
        problems = exc.problems
        unclear = [
            p for p in problems if "\n" in p or not p.startswith(mutant.source) or len(p) > 2000
        ]
        if unclear or not problems:
            detail = repr(unclear[0] if unclear else "no problem listed")[:300]
            return Result(mutant, Verdict.UNCLEAR, detail, seconds=took)
        return Result(mutant, Verdict.REJECTED, problems[0][:300], seconds=took)
    except Exception as exc:  # a bug: what the fuzzer is for
        detail = _last_line(exc) + " | " + traceback.format_exc().splitlines()[-3].strip()
        return Result(mutant, Verdict.TRACEBACK, detail, seconds=time.perf_counter() - start)
    return Result(mutant, Verdict.ACCEPTED, "", scenario, time.perf_counter() - start)


class _WallLimit(BaseException):
    """Raised in the main thread by the alarm: a BaseException, so no `except Exception` in
    the run swallows it."""


@contextlib.contextmanager
def _wall_limit(seconds: float) -> Iterator[None]:
    if seconds <= 0 or threading.current_thread() is not threading.main_thread():
        yield
        return

    def _expire(signum: int, frame: object) -> None:
        raise _WallLimit

    previous = signal.signal(signal.SIGALRM, _expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def run(
    result: Result, *, scheme: str = "active", max_time_s: float = 3600.0, wall_s: float = 120.0
) -> Result:
    """Run an accepted mutant once and classify how it ended; other results are returned as
    they are. `wall_s` (0: none) bounds the wall time, from the main thread only."""
    if result.verdict is not Verdict.ACCEPTED or result.scenario is None:
        return result
    from activeobs.experiments.run import run_scenario

    start = time.perf_counter()
    try:
        with _wall_limit(wall_s):
            artifacts = run_scenario(result.scenario, scheme, max_time_s=max_time_s)
    except _WallLimit:
        took = time.perf_counter() - start
        return replace(result, verdict=Verdict.HUNG, detail=f"over {wall_s:g} s", seconds=took)
    except Exception as exc:
        detail = _last_line(exc) + " | " + traceback.format_exc().splitlines()[-3].strip()
        took = time.perf_counter() - start
        return replace(result, verdict=Verdict.TRACEBACK, detail=detail, seconds=took)
    took = time.perf_counter() - start
    verdict = Verdict(artifacts.outcome.outcome.value)
    return replace(result, verdict=verdict, detail=artifacts.metrics.reason[:300], seconds=took)


RUN_SCHEMES = ("active", "reactive", "accompanying", "oracle")


def scheme_for(mutant: Mutant) -> str:
    """The scheme an accepted mutant runs with: each scheme in turn, by index."""
    return RUN_SCHEMES[mutant.index % len(RUN_SCHEMES)]


def fuzz_one(
    mutant: Mutant, *, run_accepted: bool = True, max_time_s: float = 3600.0, wall_s: float = 120.0
) -> Result:
    """Validate `mutant` and, if accepted and `run_accepted`, run it (`scheme_for`)."""
    result = validate(mutant)
    if not run_accepted:
        return result
    return run(result, scheme=scheme_for(mutant), max_time_s=max_time_s, wall_s=wall_s)
