from __future__ import annotations

import json
from collections.abc import Callable

from activeobs.robot.skills import FetchGoal, NavigateGoal, ScanGoal, SkillGoal, SkillResult
from activeobs.scenario import Scenario
from activeobs.sim import LibrarySim

Runner = Callable[[LibrarySim, SkillGoal], SkillResult]


def busy_scenario(library_scenario: Scenario, make_variant: Callable[..., Scenario]) -> Scenario:
    return make_variant(
        library_scenario,
        readers={"stochastic": {"rate_per_s": 0.05}},
        camera={"miss_probability": 0.2, "false_positive_rate": 0.1},
        durations={"jitter_fraction": 0.1},
    )


def session(sim: LibrarySim, run: Runner, *, scans: bool = True) -> str:
    for place in ("shelf_1", "shelf_3", "table_4", "shelf_6"):
        run(sim, NavigateGoal(place=place))
        if scans:
            run(sim, ScanGoal(place))
    run(sim, FetchGoal("book_3", "shelf_6"))
    sim.advance(sim.now_s + 30.0)
    return sim.event_log_jsonl()


def test_same_seed_gives_the_same_bytes(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    scenario = busy_scenario(library_scenario, make_variant)
    first = session(LibrarySim(scenario), run)
    second = session(LibrarySim(scenario), run)
    assert first == second
    sim = LibrarySim(scenario)
    session(sim, run)
    sim.reset()
    assert session(sim, run) == first
    assert '"event":"reader_move"' in first and '"event":"scan"' in first


def test_a_different_seed_gives_a_different_run(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    sim = LibrarySim(busy_scenario(library_scenario, make_variant))
    sim.reset(1)
    first = session(sim, run)
    sim.reset(2)
    assert session(sim, run) != first


def test_readers_do_not_depend_on_what_the_robot_does(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    sim = LibrarySim(make_variant(library_scenario, readers={"stochastic": {"rate_per_s": 0.05}}))
    session(sim, run, scans=True)
    end_s = sim.now_s
    with_scans = [r for r in sim.event_log() if r["event"].startswith("reader_")]
    sim.reset()
    session(sim, run, scans=False)
    sim.advance(max(end_s, sim.now_s))
    without_scans = [r for r in sim.event_log() if r["event"].startswith("reader_")]
    n = min(len(with_scans), len(without_scans))
    assert n > 5
    assert [r["t_s"] for r in with_scans[:n]] == [r["t_s"] for r in without_scans[:n]]


def test_log_lines_are_sorted_compact_json(sim: LibrarySim, run: Runner) -> None:
    run(sim, NavigateGoal(place="table_1"))
    lines = sim.event_log_jsonl().splitlines()
    assert len(lines) == len(sim.event_log()) >= 5
    for line in lines:
        assert json.dumps(json.loads(line), sort_keys=True, separators=(",", ":")) == line
    # Floats are rounded to 6 digits, so float noise does not reach the bytes.
    end = json.loads(lines[-1])
    assert end["event"] == "goal_end"
    assert end["t_s"] == round(end["t_s"], 6)
