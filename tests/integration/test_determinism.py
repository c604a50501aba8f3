"""A seed reproduces a run byte for byte."""

from __future__ import annotations

from activeobs.experiments.run import RunContext, run_scenario
from activeobs.scenario.schema import Movers, Scenario, StochasticMovers


def test_same_seed_same_trace_and_event_log(
    library_scenario: Scenario, library_context: RunContext
) -> None:
    first = run_scenario(library_scenario, "active", seed=3, context=library_context)
    # A fresh context: nothing cached may change the outcome.
    second = run_scenario(library_scenario, "active", seed=3)
    assert first.trace == second.trace
    assert first.sim_log == second.sim_log
    assert first.metrics == second.metrics


def test_different_seed_with_stochastic_movers_differs(
    library_scenario: Scenario, library_context: RunContext
) -> None:
    noisy = library_scenario.model_copy(
        update={
            "movers": Movers(
                events=library_scenario.movers.events,
                stochastic=StochasticMovers(rate_per_s=0.02),
            )
        }
    )
    a = run_scenario(noisy, "active", seed=1, context=library_context)
    b = run_scenario(noisy, "active", seed=2, context=library_context)
    assert a.sim_log != b.sim_log
    again = run_scenario(noisy, "active", seed=1, context=library_context)
    assert again.trace == a.trace
