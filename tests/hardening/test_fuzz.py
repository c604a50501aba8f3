"""The mutation fuzzer with a fixed seed: no traceback, every rejection one line per problem, and
what validation accepts runs to an outcome (issue #11, "Anything validate accepts must run").

A few hundred mutants are validated; a spread sample of the accepted ones is run (all of them
would take minutes; `benchmarks/bench_fuzz.py` runs a thousand and more)."""

from __future__ import annotations

import collections

import pytest

from activeobs.core.errors import ScenarioError
from activeobs.scenario import fuzz
from activeobs.scenario.fuzz import Mutant, Result, Verdict

SEED = 20260611
COUNT = 300
RUN_SAMPLE = 16
OUTCOMES = {Verdict.SUCCEEDED, Verdict.FAILED, Verdict.STALLED, Verdict.CAPPED}


@pytest.fixture(scope="module")
def validated() -> list[Result]:
    return [fuzz.validate(m) for m in fuzz.mutants(SEED, COUNT)]


def test_mutants_are_the_same_for_the_same_seed_and_cover_every_base() -> None:
    first = [(m.base, m.mutations, m.text) for m in fuzz.mutants(SEED, 40)]
    again = [(m.base, m.mutations, m.text) for m in fuzz.mutants(SEED, 40)]
    assert first == again
    assert first != [(m.base, m.mutations, m.text) for m in fuzz.mutants(SEED + 1, 40)]
    assert {base for base, _, _ in first} == set(fuzz.BASES)


def test_no_mutant_gives_a_traceback_or_an_unclear_rejection(validated: list[Result]) -> None:
    bugs = [r for r in validated if r.verdict in (Verdict.TRACEBACK, Verdict.UNCLEAR)]
    assert not bugs, [(r.mutant.index, r.mutant.mutations, r.detail) for r in bugs]
    counts = collections.Counter(r.verdict for r in validated)
    # The mix is a real one: most mutants are refused, and some pass.
    assert counts[Verdict.REJECTED] > COUNT // 2
    assert counts[Verdict.ACCEPTED] >= RUN_SAMPLE


def test_every_rejection_names_the_file_and_line(validated: list[Result]) -> None:
    for result in validated:
        if result.verdict is Verdict.REJECTED:
            assert result.detail.startswith(f"{result.mutant.source}:"), result.detail


def test_a_sample_of_accepted_mutants_runs_to_an_outcome(validated: list[Result]) -> None:
    accepted = [r for r in validated if r.verdict is Verdict.ACCEPTED]
    step = len(accepted) / RUN_SAMPLE
    sample = [accepted[int(i * step)] for i in range(RUN_SAMPLE)]
    ran = [
        fuzz.run(r, scheme=fuzz.scheme_for(r.mutant), max_time_s=3600.0, wall_s=60.0)
        for r in sample
    ]
    bad = [
        (r.mutant.index, r.mutant.mutations, r.verdict, r.detail)
        for r in ran
        if r.verdict not in OUTCOMES
    ]
    assert not bad
    assert {fuzz.scheme_for(r.mutant) for r in sample} == set(fuzz.RUN_SCHEMES)


# --- the fuzzer itself can tell a bug -----------------------------------------------------------


def _mutant(text: str = "name: x\n") -> Mutant:
    return Mutant(0, "library", ("by hand",), text)


def test_an_exception_from_validation_is_a_traceback(monkeypatch: pytest.MonkeyPatch) -> None:
    def broken(*args: object, **kwargs: object) -> None:
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(fuzz, "parse_scenario", broken)
    result = fuzz.validate(_mutant())
    assert result.verdict is Verdict.TRACEBACK
    assert result.detail.startswith("ZeroDivisionError: a bug")


@pytest.mark.parametrize(
    "problems",
    [["mutant-0.yaml:1: a\nsecond line"], ["elsewhere.yaml:1: x"], []],
    ids=["two-lines", "other-file", "none"],
)
def test_a_rejection_that_is_not_one_line_naming_the_file_is_unclear(
    monkeypatch: pytest.MonkeyPatch, problems: list[str]
) -> None:
    def refuse(*args: object, **kwargs: object) -> None:
        raise ScenarioError("mutant-0.yaml", problems)

    monkeypatch.setattr(fuzz, "parse_scenario", refuse)
    assert fuzz.validate(_mutant()).verdict is Verdict.UNCLEAR


def test_a_run_over_its_wall_limit_is_hung() -> None:
    text = fuzz._base_text("warehouse")
    result = fuzz.validate(_mutant(text))
    assert result.verdict is Verdict.ACCEPTED
    hung = fuzz.run(result, wall_s=0.05)
    assert hung.verdict is Verdict.HUNG and hung.detail == "over 0.05 s"


def test_only_accepted_mutants_are_run() -> None:
    rejected = Result(_mutant(), Verdict.REJECTED, "mutant-0.yaml:1: x")
    assert fuzz.run(rejected) is rejected
