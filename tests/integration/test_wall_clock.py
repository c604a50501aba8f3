"""Wall-clock mode, as on a real robot: time passes while agents think; deliveries still
succeed."""

from __future__ import annotations

from activeobs.experiments.run import RunContext, run_scenario
from activeobs.scenario.schema import Scenario


def test_active_run_on_wall_time_delivers_everything(
    library_scenario: Scenario, library_context: RunContext
) -> None:
    virtual = run_scenario(library_scenario, "active", context=library_context)
    wall = run_scenario(
        library_scenario, "active", context=library_context, wall_clock_speedup=100.0
    )
    assert wall.metrics.success and wall.metrics.deliveries == 3
    assert wall.metrics.failed_task_behaviors == 0
    # Thinking takes time on a wall clock, so the run can only be slower, never faster.
    assert wall.metrics.total_time_s >= virtual.metrics.total_time_s - 1.0
