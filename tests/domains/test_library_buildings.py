from __future__ import annotations

import pytest

from activeobs.domains.library.buildings import PLACES_PER_ROOM, grid_building
from activeobs.scenario import check_scenario


@pytest.mark.parametrize(
    ("n_places", "seed"), [(2, 0), (6, 0), (24, 1), (96, 2), (200, 0), (200, 7)]
)
def test_generated_buildings_are_valid_scenarios(n_places: int, seed: int) -> None:
    scenario = grid_building(n_places, seed=seed)
    # Layout checks included: furniture clear of walls, access poses clear and reachable.
    assert check_scenario(scenario) == []
    assert len(scenario.world.places) == n_places
    assert {p.type for p in scenario.world.places} == {"shelf", "table"}
    if n_places > 4 * PLACES_PER_ROOM:
        assert scenario.world.walls  # rooms are separated by walls (a few edges are open)
    assert len(scenario.tasks) == min(3, len(scenario.objects))


def test_the_same_seed_gives_the_same_building() -> None:
    assert grid_building(96, seed=4) == grid_building(96, seed=4)
    assert grid_building(96, seed=4).world != grid_building(96, seed=5).world


def test_book_and_task_counts_can_be_chosen() -> None:
    scenario = grid_building(30, seed=1, n_books=10, n_tasks=4)
    assert len(scenario.objects) == 10 and len(scenario.tasks) == 4
    assert check_scenario(scenario) == []
    # Crowded: 100 books on 25 shelves of 5 slots, 12 deliveries to 5 tables of 3.
    crowded = grid_building(30, seed=3, n_books=100, n_tasks=12)
    assert check_scenario(crowded) == []
    with pytest.raises(ValueError, match="do not fit"):
        grid_building(30, seed=3, n_books=126)


def test_a_building_needs_a_shelf_and_a_table() -> None:
    with pytest.raises(ValueError, match="at least 2"):
        grid_building(1, seed=0)


def test_moved_books_are_elsewhere_than_their_stale_prior() -> None:
    plain = grid_building(60, seed=2, n_books=20, n_tasks=6)
    scenario = grid_building(60, seed=2, n_books=20, n_tasks=6, moved=3)
    check_scenario(scenario)
    believed = {p.fact: p for p in scenario.knowledge.prior}
    for before, after in zip(plain.objects, scenario.objects, strict=True):
        prior = believed[f"on({before.name}, {before.at})"]
        if before.name in ("book_1", "book_2", "book_3"):
            assert after.at != before.at and after.at.startswith("shelf_")
            assert prior.age_s == 900.0
        else:
            assert after.at == before.at and prior.age_s == 0.0
    assert scenario.tasks == plain.tasks
