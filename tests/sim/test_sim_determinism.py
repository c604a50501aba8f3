"""One seed, one run: the event log is reproduced byte for byte, and its streams stay apart."""

from __future__ import annotations

import json
from collections.abc import Callable

from activeobs.robot.skills import (
    NavigateGoal,
    PickGoal,
    PlaceGoal,
    ScanGoal,
    SkillGoal,
    SkillResult,
    SkillState,
)
from activeobs.scenario import Scenario
from activeobs.sim import WorldSim

Runner = Callable[[WorldSim, SkillGoal], SkillResult]


def busy_scenario(library_scenario: Scenario, make_variant: Callable[..., Scenario]) -> Scenario:
    return make_variant(
        library_scenario,
        movers={"stochastic": {"rate_per_s": 0.05}},
        camera={"miss_probability": 0.2, "false_positive_rate": 0.1},
        simulation={"jitter_fraction": 0.1},
    )


def session(sim: WorldSim, run: Runner, *, scans: bool = True) -> str:
    for place in ("shelf_1", "shelf_3", "table_4", "shelf_6"):
        run(sim, NavigateGoal(place=place))
        if scans:
            run(sim, ScanGoal(place, nominal_s=8.0))
    run(sim, PickGoal("book_3", "shelf_6", nominal_s=25.0))
    sim.advance(sim.now_s + 30.0)
    return sim.event_log_jsonl()


def test_same_seed_gives_the_same_bytes(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    scenario = busy_scenario(library_scenario, make_variant)
    first = session(WorldSim(scenario), run)
    second = session(WorldSim(scenario), run)
    assert first == second
    sim = WorldSim(scenario)
    session(sim, run)
    sim.reset()
    assert session(sim, run) == first
    assert '"event":"mover_move"' in first and '"event":"scan"' in first


def test_a_different_seed_gives_a_different_run(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    sim = WorldSim(busy_scenario(library_scenario, make_variant))
    sim.reset(1)
    first = session(sim, run)
    sim.reset(2)
    assert session(sim, run) != first


def ward_session(sim: WorldSim, run: Runner) -> str:
    """Fetch parcel_1 and hand it to patient_1, retrying each failed step a few times."""
    for goal in (
        NavigateGoal(place="rack_1"),
        PickGoal("parcel_1", "rack_1", nominal_s=10.0),
        NavigateGoal(place="room_1"),
        ScanGoal("room_1", nominal_s=6.0),
        PlaceGoal("room_1", "parcel_1", recipient="patient_1", nominal_s=5.0),
    ):
        for _ in range(3):
            if run(sim, goal).state is SkillState.SUCCEEDED:
                break
    sim.advance(sim.now_s + 60.0)
    return sim.event_log_jsonl()


def test_same_seed_gives_the_same_bytes_with_faults_jitter_and_movers(
    make_ward: Callable[..., Scenario], run: Runner
) -> None:
    scenario = make_ward(
        simulation={"jitter_fraction": 0.2, "absent_attempt_s": 15.0},
        faults={"navigation_abort": 0.3, "grasp_failure": 0.3, "place_failure": 0.3},
        movers={"stochastic": {"rate_per_s": 0.02}},
        camera={"miss_probability": 0.2, "false_positive_rate": 0.2},
    )
    assert scenario.is_random()
    first = ward_session(WorldSim(scenario), run)
    assert ward_session(WorldSim(scenario), run) == first
    sim = WorldSim(scenario)
    sim.reset(11)
    other = ward_session(sim, run)
    assert other != first
    sim.reset()  # back to the scenario's seed
    assert ward_session(sim, run) == first
    events = {json.loads(line)["event"] for line in first.splitlines() + other.splitlines()}
    assert {"goal_end", "mover_move", "scan"} <= events


def test_movers_do_not_depend_on_what_the_robot_does(
    library_scenario: Scenario, make_variant: Callable[..., Scenario], run: Runner
) -> None:
    sim = WorldSim(make_variant(library_scenario, movers={"stochastic": {"rate_per_s": 0.05}}))
    session(sim, run, scans=True)
    end_s = sim.now_s
    with_scans = [r for r in sim.event_log() if r["event"].startswith("mover_")]
    sim.reset()
    session(sim, run, scans=False)
    sim.advance(max(end_s, sim.now_s))
    without_scans = [r for r in sim.event_log() if r["event"].startswith("mover_")]
    n = min(len(with_scans), len(without_scans))
    assert n > 5
    assert [r["t_s"] for r in with_scans[:n]] == [r["t_s"] for r in without_scans[:n]]


def test_log_lines_are_sorted_compact_json(sim: WorldSim, run: Runner) -> None:
    run(sim, NavigateGoal(place="table_1"))
    lines = sim.event_log_jsonl().splitlines()
    assert len(lines) == len(sim.event_log()) >= 5
    for line in lines:
        assert json.dumps(json.loads(line), sort_keys=True, separators=(",", ":")) == line
    # Floats are rounded to 6 digits, so float noise does not reach the bytes.
    end = json.loads(lines[-1])
    assert end["event"] == "goal_end"
    assert end["t_s"] == round(end["t_s"], 6)
