"""Decay models: the contract every model keeps, and the exponential model's numbers."""

from __future__ import annotations

import math

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from activeobs.domain.facts import Fact
from activeobs.knowledge.base import KnowledgeBase, Source
from activeobs.knowledge.decay import DecayModel, ExponentialDecay, NoDecay
from activeobs.scenario.schema import Knowledge

unit = st.floats(min_value=0.0, max_value=1.0)
# Subnormal thresholds would test float underflow, not the models.
thresholds = st.one_of(st.just(0.0), st.floats(min_value=1e-6, max_value=1.0))
ages = st.floats(min_value=-1e3, max_value=1e6)
predicates = st.sampled_from(["on", "holding", "open"])

MODELS: list[DecayModel] = [
    ExponentialDecay({"on": 600.0, "open": 5.0}, default_half_life_s=60.0),
    # The robot's own facts (holding) never go stale; the others still decay.
    ExponentialDecay({"on": 600.0, "holding": math.inf}, default_half_life_s=60.0),
    NoDecay(),
]
MODEL_IDS = ["exponential", "exponential-with-infinite", "none"]


@pytest.mark.parametrize("model", MODELS, ids=MODEL_IDS)
@settings(max_examples=80, deadline=None)
@given(initial=unit, a=ages, b=ages, predicate=predicates)
def test_confidence_in_unit_interval_and_non_increasing(
    model: DecayModel, initial: float, a: float, b: float, predicate: str
) -> None:
    young, old = min(a, b), max(a, b)
    c_young = model.confidence(initial, young, predicate)
    c_old = model.confidence(initial, old, predicate)
    assert 0.0 <= c_old <= c_young <= initial <= 1.0


@pytest.mark.parametrize("model", MODELS, ids=MODEL_IDS)
@settings(max_examples=50, deadline=None)
@given(initial=unit, predicate=predicates)
def test_confidence_is_initial_at_age_zero(
    model: DecayModel, initial: float, predicate: str
) -> None:
    assert model.confidence(initial, 0.0, predicate) == initial
    assert model.confidence(initial, -5.0, predicate) == initial


@pytest.mark.parametrize("model", MODELS, ids=MODEL_IDS)
@settings(max_examples=80, deadline=None)
@given(initial=unit, threshold=thresholds, predicate=predicates)
def test_age_at_threshold_is_where_confidence_drops_below(
    model: DecayModel, initial: float, threshold: float, predicate: str
) -> None:
    age = model.age_at_threshold(initial, threshold, predicate)
    if age is None:
        # Never below: not now, not in a very long time.
        assert model.confidence(initial, 0.0, predicate) >= threshold
        assert model.confidence(initial, 1e9, predicate) >= threshold or threshold == 0.0
        return
    assert age >= 0.0
    after = age + max(1e-6, age * 1e-9)
    assert model.confidence(initial, after, predicate) < threshold
    if age > 0.0:
        assert model.confidence(initial, age * (1 - 1e-9), predicate) >= threshold * (1 - 1e-9)


def _never_decays(model: DecayModel, predicate: str) -> bool:
    return isinstance(model, ExponentialDecay) and model.half_life_s(predicate) == math.inf


def test_exponential_halves_every_half_life() -> None:
    decay = ExponentialDecay({"on": 600.0}, default_half_life_s=60.0)
    assert decay.confidence(0.9, 600.0, "on") == pytest.approx(0.45)
    assert decay.confidence(0.9, 1200.0, "on") == pytest.approx(0.225)
    assert decay.confidence(1.0, 60.0, "other") == pytest.approx(0.5)  # the default half-life
    assert decay.age_at_threshold(0.9, 0.45, "on") == pytest.approx(600.0)
    assert decay.age_at_threshold(0.5, 0.6, "on") == 0.0  # already below
    assert decay.age_at_threshold(0.6, 0.6, "on") == 0.0  # below from any age > 0
    assert decay.age_at_threshold(0.6, 0.0, "on") is None  # never reaches 0


def test_no_decay_crosses_only_if_already_below() -> None:
    assert NoDecay().age_at_threshold(0.5, 0.6, "on") == 0.0
    assert NoDecay().age_at_threshold(0.6, 0.6, "on") is None
    assert NoDecay().confidence(0.7, 1e9, "on") == 0.7


def test_built_from_the_scenarios_knowledge_section() -> None:
    knowledge = Knowledge(default_half_life_s=100.0, half_life_s={"on": 10.0})
    decay = ExponentialDecay(knowledge.half_life_s, knowledge.default_half_life_s)
    assert decay.half_life_s("on") == 10.0
    assert decay.half_life_s("holding") == 100.0
    assert decay.confidence(1.0, 10.0, "on") == pytest.approx(0.5)
    assert decay.confidence(1.0, 100.0, "holding") == pytest.approx(0.5)


@settings(max_examples=60, deadline=None)
@given(initial=unit, threshold=thresholds, age=st.floats(min_value=0.0, max_value=1e12))
def test_an_infinite_half_life_never_decays_nor_crosses_a_threshold(
    initial: float, threshold: float, age: float
) -> None:
    assume(initial != threshold)  # the known bug, tested below
    decay = ExponentialDecay({"holding": math.inf}, default_half_life_s=60.0)
    assert decay.half_life_s("holding") == math.inf
    assert decay.confidence(initial, age, "holding") == initial
    crossing = decay.age_at_threshold(initial, threshold, "holding")
    if initial >= threshold:
        assert crossing is None  # never: it keeps its confidence for ever
    else:
        assert crossing == 0.0  # below it already, at age 0
    # Other predicates of the same model still decay.
    assert decay.confidence(1.0, 60.0, "on") == pytest.approx(0.5)


def test_an_infinite_half_life_at_the_threshold_never_crosses_it() -> None:
    decay = ExponentialDecay({"holding": math.inf}, default_half_life_s=60.0)
    assert decay.confidence(0.6, 1e9, "holding") >= 0.6  # never below ...
    assert decay.age_at_threshold(0.6, 0.6, "holding") is None  # ... so no crossing
    assert decay.age_at_threshold(1.0, 1.0, "holding") is None


def test_an_infinite_half_life_keeps_a_belief_fresh_in_the_knowledge_base() -> None:
    decay = ExponentialDecay({"holding": math.inf}, default_half_life_s=60.0)
    kb = KnowledgeBase(decay, {"holding": 1})
    held, seen = Fact("holding", ("robot", "book_1")), Fact("on", ("book_2", "shelf_1"))
    kb.tell(held, t_s=0.0, source=Source.INFERRED, confidence=0.9)
    kb.tell(seen, t_s=0.0, source=Source.OBSERVED, confidence=0.9)
    assert kb.crossing_s(held, 0.6) is None
    assert kb.next_crossing_s(0.6) == pytest.approx(kb.crossing_s(seen, 0.6))
    assert kb.due_crossings(1e9, 0.6) == [seen]  # only the decaying one
    assert kb.confidence(held, 1e9) == 0.9


@pytest.mark.parametrize("half_life_s", [0.0, -1.0, -math.inf, math.nan])
def test_bad_half_life_is_rejected(half_life_s: float) -> None:
    with pytest.raises(ValueError, match="half-life"):
        ExponentialDecay({"on": half_life_s}, default_half_life_s=10.0)
    with pytest.raises(ValueError, match="half-life"):
        ExponentialDecay({}, default_half_life_s=half_life_s)


@pytest.mark.parametrize("model", MODELS, ids=MODEL_IDS)
@pytest.mark.parametrize("initial", [-0.1, 1.5, math.nan])
def test_initial_outside_unit_interval_is_rejected(model: DecayModel, initial: float) -> None:
    with pytest.raises(ValueError, match="initial"):
        model.confidence(initial, 1.0, "on")
    with pytest.raises(ValueError, match="initial"):
        model.age_at_threshold(initial, 0.5, "on")
