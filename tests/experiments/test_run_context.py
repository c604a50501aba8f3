"""A RunContext's simulator is reused across runs, reset each time, and shares its path
planner with the agents' map: runs through one context are the runs of fresh ones."""

from __future__ import annotations

from activeobs.experiments.run import RunContext, run_scenario
from activeobs.scenario import Scenario, load_scenario
from activeobs.scenario.schema import Movers, StochasticMovers


def _noisy_library() -> Scenario:
    """Readers who move books at random: the seed changes the run. (The library's plans are
    found by searches that end on their own, so they do not depend on the machine's load.)"""
    library = load_scenario("library")
    movers = Movers(events=library.movers.events, stochastic=StochasticMovers(rate_per_s=0.02))
    return library.model_copy(update={"movers": movers})


def test_runs_through_one_context_match_runs_through_fresh_contexts() -> None:
    scenario = _noisy_library()
    shared = RunContext.for_scenario(scenario)
    order = [("active", 1), ("reactive", 2), ("active", 1)]
    reused = [run_scenario(scenario, s, seed=k, context=shared) for s, k in order]
    fresh = [
        run_scenario(scenario, s, seed=k, context=RunContext.for_scenario(scenario))
        for s, k in order[:2]
    ]
    other_seed = run_scenario(scenario, "active", seed=2, context=shared)
    assert other_seed.sim_log != reused[0].sim_log  # the seed matters here
    assert reused[0].trace == fresh[0].trace and reused[1].trace == fresh[1].trace
    assert reused[2].trace == reused[0].trace  # nothing of the run before left in the simulator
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
