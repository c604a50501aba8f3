"""The random library generator: valid, reproducible, varied, and physically sensible."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import textwrap

import pytest

from activeobs.agents.map_services import FloorPlanServices
from activeobs.domain.facts import Fact
from activeobs.experiments.random_worlds import (
    TINY_PROFILE,
    random_library,
)
from activeobs.scenario import Scenario, check_scenario, dump_scenario, parse_scenario
from activeobs.scenario.schema import Side
from activeobs.world.floorplan import FloorPlan
from activeobs.world.motion import MotionModel, NavigationEstimator
from activeobs.world.paths import PathPlanner

SEEDS = range(200)


def shelves(s: Scenario) -> list[str]:
    return [p.name for p in s.world.places if p.type == "shelf"]


def tables(s: Scenario) -> list[str]:
    return [p.name for p in s.world.places if p.type == "table"]


def deliveries(s: Scenario) -> list[tuple[str, str]]:
    """(book, table) of each task on(book, table)."""
    return [(f.args[0], f.args[1]) for f in map(Fact.parse, s.tasks)]


def prior_places(s: Scenario) -> list[tuple[str, str]]:
    return [(f.args[0], f.args[1]) for f in (Fact.parse(p.fact) for p in s.knowledge.prior)]


@pytest.fixture(scope="module")
def layouts() -> dict[int, Scenario]:
    return {seed: random_library(seed) for seed in SEEDS}


def test_every_layout_validates(layouts: dict[int, Scenario]) -> None:
    for seed, scenario in layouts.items():
        assert check_scenario(scenario) == [], seed


def test_a_layout_reads_back_from_its_yaml(layouts: dict[int, Scenario]) -> None:
    for seed in range(0, 200, 10):
        assert parse_scenario(dump_scenario(layouts[seed])) == layouts[seed], seed


def test_same_seed_same_bytes_different_seeds_differ(layouts: dict[int, Scenario]) -> None:
    for seed in (0, 7, 199):
        assert dump_scenario(random_library(seed)) == dump_scenario(layouts[seed])
    # JSON, not YAML, to compare them all: the same fields, ten times faster to write.
    encoded = {s.model_dump_json() for s in layouts.values()}
    assert len(encoded) == len(layouts)
    tiny = random_library(7, profile=TINY_PROFILE)
    assert tiny.model_dump_json() != layouts[7].model_dump_json()


def test_same_bytes_in_another_process_with_another_hash_seed() -> None:
    """No dependence on set or dict order that changes between interpreters."""
    script = textwrap.dedent(
        """
        import hashlib
        from activeobs.experiments.random_worlds import random_library
        from activeobs.scenario import dump_scenario
        text = "".join(dump_scenario(random_library(s)) for s in (3, 42, 150))
        print(hashlib.sha256(text.encode()).hexdigest())
        """
    )
    here = "".join(dump_scenario(random_library(s)) for s in (3, 42, 150))
    expected = hashlib.sha256(here.encode()).hexdigest()
    result = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONHASHSEED": "12345"},
    )
    assert result.stdout.strip() == expected


def test_the_draws_cover_what_the_generator_claims(layouts: dict[int, Scenario]) -> None:
    scenarios = list(layouts.values())

    def share(predicate: object) -> float:
        assert callable(predicate)
        return sum(bool(predicate(s)) for s in scenarios) / len(scenarios)

    def true_place_after_moves_at_zero(s: Scenario, book: str) -> str:
        place = next(b.at for b in s.objects if b.name == book)
        for event in sorted(s.movers.events, key=lambda e: e.t_s):
            if event.t_s == 0.0 and event.object == book and event.from_place == place:
                place = event.to_place
        return place

    def has_wrong_prior(s: Scenario) -> bool:
        return any(
            place != true_place_after_moves_at_zero(s, book) for book, place in prior_places(s)
        )

    widths = [s.world.room.width_m for s in scenarios]
    heights = [s.world.room.height_m for s in scenarios]
    assert min(widths) <= 10.0 and max(widths) >= 26.0
    assert min(heights) <= 8.0 and max(heights) >= 17.0
    n_books = [len(s.objects) for s in scenarios]
    assert min(n_books) == 3 and max(n_books) == 12
    faults = [
        (s.faults.navigation_abort, s.faults.grasp_failure, s.faults.place_failure)
        for s in scenarios
    ]
    assert max(max(f) for f in faults) <= 0.1
    bounds = {
        "no prior at all": share(lambda s: not s.knowledge.prior),
        "a prior for every book": share(lambda s: len(s.knowledge.prior) == len(s.objects)),
        "some books without a prior": share(lambda s: 0 < len(s.knowledge.prior) < len(s.objects)),
        "a wrong prior": share(has_wrong_prior),
        "a stale prior (age above a half-life)": share(
            lambda s: any(p.age_s > s.knowledge.default_half_life_s for p in s.knowledge.prior)
        ),
        "skill faults": share(lambda s: any(f > 0.0 for f in s.faults.model_dump().values())),
        "no skill faults": share(lambda s: all(f == 0.0 for f in s.faults.model_dump().values())),
        "interior walls": share(lambda s: s.world.walls),
        "no door": share(lambda s: s.world.room.door_x_m is None),
        "a camera that misses": share(lambda s: s.camera.miss_probability > 0.0),
        "a perfect camera": share(
            lambda s: s.camera.miss_probability == 0.0 and s.camera.false_positive_rate == 0.0
        ),
        "false positives": share(lambda s: s.camera.false_positive_rate > 0.0),
        "moves before the run": share(lambda s: any(e.t_s == 0.0 for e in s.movers.events)),
        "moves during the run": share(lambda s: any(e.t_s > 0.0 for e in s.movers.events)),
        "random readers": share(lambda s: s.movers.stochastic.rate_per_s > 0.0),
        "readers that take delivered books": share(lambda s: not s.movers.spare_delivered),
        "unbounded navigation": share(lambda s: s.limits_s.get("goto_shelf") is None),
        "a search limit": share(lambda s: s.limits_s.get("search") is not None),
        "jitter": share(lambda s: s.simulation.jitter_fraction > 0.0),
        "books without a task": share(lambda s: len(s.tasks) < len(s.objects)),
        "a book lying on a table": share(lambda s: any(b.at in tables(s) for b in s.objects)),
        "a search order": share(lambda s: s.search_order),
        "no detour budget to speak of": share(lambda s: s.scheduling.max_detour_s < 10.0),
    }
    rare = {what: value for what, value in bounds.items() if not 0.03 <= value <= 0.97}
    assert not rare, f"features (nearly) never or always drawn: {rare}"
    furniture = [f for s in scenarios for f in s.world.places]
    assert {f.face for f in furniture} == set(Side)
    explicit = sum(f.slots is not None for f in furniture) / len(furniture)
    assert 0.3 < explicit < 0.9  # explicit slot counts and the defaults both appear


def test_task_books_start_on_shelves_and_readers_move_books_to_shelves(
    layouts: dict[int, Scenario],
) -> None:
    """The generator's own rules, beyond validation: a delivery is never impossible because
    a table is full or the book was never where a search could find it."""
    for seed, s in layouts.items():
        on_shelves = set(shelves(s))
        tasked = {book for book, _ in deliveries(s)}
        assert all(b.at in on_shelves for b in s.objects if b.name in tasked), seed
        assert all(e.to_place in on_shelves for e in s.movers.events), seed
        assert set(s.movers.stochastic.places) <= on_shelves, seed
        capacity = {f.name: s.world.slots_of(f) for f in s.world.places}
        for table in tables(s):
            lying = sum(b.at == table for b in s.objects)
            delivered = sum(to == table for _, to in deliveries(s))
            assert lying + delivered <= capacity[table], (seed, table)


@pytest.mark.parametrize("seed", [0, 5, 17, 60, 123])
def test_navigation_limits_leave_room_for_the_longest_real_drive(
    layouts: dict[int, Scenario], seed: int
) -> None:
    """Limits from the generator's own shortest paths are above what the simulator's planner
    says the longest drive takes: a tight limit is tight, never impossible."""
    s = layouts[seed]
    floorplan = FloorPlan.from_scenario(s)
    estimator = NavigationEstimator(
        floorplan, PathPlanner(floorplan, s.robot.radius_m), MotionModel.from_scenario(s.robot)
    )
    origins = [floorplan.start_pose, *(p.access_pose for p in floorplan.places.values())]
    for kind, limit_s in (
        ("shelf", s.limits_s.get("goto_shelf")),
        ("table", s.limits_s.get("goto_table")),
    ):
        if limit_s is None:
            continue
        longest_s = max(
            estimator.estimate_s(origin, place.access_pose)
            for place in floorplan.places.values()
            if place.type == kind
            for origin in origins
            if origin != place.access_pose
        )
        assert longest_s <= limit_s, (seed, kind, longest_s, limit_s)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_every_place_has_a_viewpoint_for_the_agents(
    layouts: dict[int, Scenario], seed: int
) -> None:
    """What the agents will use: a reachable pose that covers each whole place."""
    services = FloorPlanServices.from_scenario(layouts[seed])
    for place in services.floorplan.places:
        assert services.viewpoints(place), (seed, place)


def test_tiny_profile_stays_tiny() -> None:
    for seed in range(40):
        s = random_library(seed, profile=TINY_PROFILE)
        assert check_scenario(s) == []
        assert s.world.room.width_m <= TINY_PROFILE.width_m[1]
        assert len(s.objects) <= TINY_PROFILE.books[1]
        assert len(shelves(s)) <= TINY_PROFILE.shelves[1]
