"""Generated libraries: deterministic, consistent, and a travel model that behaves."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.domain.facts import Fact
from activeobs.domains.library.synthetic import HERE, straight_line_travel, synthetic_library
from activeobs.scenario import check_scenario


@pytest.mark.parametrize("n_books", [1, 3, 10, 30])
def test_synthetic_libraries_are_valid_scenarios(n_books: int) -> None:
    scenario = synthetic_library(n_books, seed=4)
    assert check_scenario(scenario) == []
    assert len(scenario.objects) == len(scenario.tasks) == len(scenario.knowledge.prior) == n_books
    types = {p.name: p.type for p in scenario.world.places}
    assert {types[o.at] for o in scenario.objects} == {"shelf"}
    assert {types[Fact.parse(t).args[1]] for t in scenario.tasks} == {"table"}


def test_same_arguments_same_library() -> None:
    assert synthetic_library(10, seed=3) == synthetic_library(10, seed=3)
    assert synthetic_library(10, seed=3) != synthetic_library(10, seed=4)


def test_at_least_one_book() -> None:
    with pytest.raises(ValueError, match="n_books"):
        synthetic_library(0)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 1000), data=st.data())
def test_straight_line_travel_is_a_metric(seed: int, data: st.DataObject) -> None:
    scenario = synthetic_library(6, seed=seed)
    travel = straight_line_travel(scenario)
    names = st.sampled_from([HERE, *scenario.place_names()])
    a, b, c = data.draw(names), data.draw(names), data.draw(names)
    ab, ba, ac, bc, aa = travel([(a, b), (b, a), (a, c), (b, c), (a, a)])
    assert aa == 0.0
    assert ab == pytest.approx(ba)
    assert ac <= ab + bc + 1e-9
