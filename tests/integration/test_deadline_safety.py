"""Property: an observation never makes a task behavior overrun its maximum execution time.

Whole active runs on variants of the library with tight limits, small or large safety margins,
cheap or expensive scans and timing jitter. Any task behavior that was suspended for an
observation must still end within its limit.
"""

from __future__ import annotations

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from activeobs.experiments.run import RunContext, run_scenario
from activeobs.scenario.schema import Scenario
from tests.integration.conftest import behavior_events


@settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    nav_limit_s=st.floats(30.0, 90.0),
    margin_s=st.floats(2.0, 8.0),
    max_detour_s=st.floats(5.0, 60.0),
    scan_s=st.floats(2.0, 12.0),
    jitter=st.sampled_from([0.0, 0.05, 0.1]),
    seed=st.integers(0, 1000),
)
def test_suspended_task_behaviors_end_within_their_limit(
    library_scenario: Scenario,
    library_context: RunContext,
    nav_limit_s: float,
    margin_s: float,
    max_detour_s: float,
    scan_s: float,
    jitter: float,
    seed: int,
) -> None:
    s = library_scenario
    variant = s.model_copy(
        update={
            "limits_s": {**s.limits_s, "goto_shelf": nav_limit_s, "goto_table": nav_limit_s},
            "scheduling": s.scheduling.model_copy(
                update={"safety_margin_s": margin_s, "max_detour_s": max_detour_s}
            ),
            "durations_s": {**s.durations_s, "search": scan_s, "verify": scan_s},
            "simulation": s.simulation.model_copy(update={"jitter_fraction": jitter}),
        }
    )
    context = RunContext(
        variant, services=library_context.services, planner=library_context.planner
    )
    run = run_scenario(variant, "active", seed=seed, context=context)
    events = behavior_events(run.trace)
    started: dict[str, float] = {}
    suspended: set[str] = set()
    for e in events:
        if e["category"] != "task":
            continue
        bid = e["behavior_id"]
        if e["event"] == "start":
            started[bid] = e["t_s"]
        elif e["event"] == "suspend":
            suspended.add(bid)
        elif e["event"] in ("end", "fail", "cancel") and bid in suspended:
            limit = e["max_duration_s"]
            assert limit is not None
            event("a suspended task behavior was checked")
            assert e["t_s"] - started[bid] <= limit + 1e-6, (
                f"{e['name']}{e['args']} took {e['t_s'] - started[bid]:.2f} s > {limit:.2f} s"
            )
