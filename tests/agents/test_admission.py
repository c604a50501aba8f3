"""The deadline-safe admission test of Algorithm 4."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.agents.scheduler import admit

times = st.floats(min_value=0.0, max_value=200.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(elapsed=times, there=times, work=times, back=times, margin=st.floats(0.0, 10.0), limit=times)
def test_a_granted_observation_never_makes_the_task_overrun(
    elapsed: float, there: float, work: float, back: float, margin: float, limit: float
) -> None:
    check = admit(
        elapsed_s=elapsed,
        travel_to_s=there,
        work_s=work,
        rejoin_s=back,
        margin_s=margin,
        max_duration_s=limit,
    )
    if check.granted:
        # If every estimate holds, the task behavior ends within its limit.
        assert elapsed + there + work + back <= limit - margin + 1e-9


def test_the_papers_residual_time_rule_would_admit_an_overrun() -> None:
    # Residual time 30 s, observation cost 20 s: the paper's rule grants it, yet the way back to
    # the route (15 s) makes the behavior end at 40 + 20 + 15 = 75 s > 70 s.
    elapsed, cost, back, limit = 40.0, 20.0, 15.0, 70.0
    assert cost < limit - elapsed
    check = admit(
        elapsed_s=elapsed,
        travel_to_s=12.0,
        work_s=8.0,
        rejoin_s=back,
        margin_s=0.0,
        max_duration_s=limit,
    )
    assert not check.granted
    assert "75.0 > 70.0" in check.reason


def test_unbounded_behavior_always_admits() -> None:
    check = admit(
        elapsed_s=1e6, travel_to_s=1.0, work_s=1.0, rejoin_s=1.0, margin_s=0.0, max_duration_s=None
    )
    assert check.granted
