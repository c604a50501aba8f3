"""A RunContext's simulator is reused across runs, reset each time, and shares its path
planner with the agents' map: runs through one context are the runs of fresh ones."""

from __future__ import annotations

from activeobs.experiments.run import RunContext, run_scenario
from activeobs.scenario import load_scenario


def test_runs_through_one_context_match_runs_through_fresh_contexts() -> None:
    scenario = load_scenario("hospital")  # patients walk: the seed changes the run
    shared = RunContext.for_scenario(scenario)
    reused = [
        run_scenario(scenario, s, seed=k, context=shared)
        for s, k in [("active", 3), ("reactive", 4), ("active", 3)]
    ]
    fresh = [
        run_scenario(scenario, s, seed=k, context=RunContext.for_scenario(scenario))
        for s, k in [("active", 3), ("reactive", 4)]
    ]
    assert reused[0].trace == fresh[0].trace and reused[1].trace == fresh[1].trace
    assert reused[2].trace == reused[0].trace  # nothing of run 2 left in the simulator
    assert reused[2].sim_log == fresh[0].sim_log


def test_the_agents_map_plans_with_the_simulators_path_planner() -> None:
    scenario = load_scenario("library")
    context = RunContext.for_scenario(scenario)
    sim = context.simulator()
    assert context.simulator() is sim
    assert context.services._estimator.planner is sim.planner  # type: ignore[attr-defined]


def test_a_context_for_another_scenario_does_not_lend_its_simulator() -> None:
    library = load_scenario("library")
    variant = library.model_copy(update={"seed": library.seed + 1})
    context = RunContext.for_scenario(library)
    sim = context.simulator()
    run = run_scenario(variant, "active", context=context)
    assert run.outcome.success
    assert context.simulator() is sim
    assert sim.ground_truth.odometry_m() == 0.0  # untouched: the variant had its own
