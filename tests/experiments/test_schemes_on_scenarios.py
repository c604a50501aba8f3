"""Each scheme on small scenarios where the right behavior is known in advance."""

from __future__ import annotations

import json

import pytest

from activeobs.domain.behaviors import ObservationKind
from activeobs.domains.registry import make_domain
from activeobs.experiments.metrics import behavior_intervals
from activeobs.experiments.run import RunArtifacts
from activeobs.scenario import Scenario

# --- no moved books: prior knowledge is correct and fresh -----------------------------------------


def test_no_moves_every_scheme_delivers_everything(no_moves_runs: dict[str, RunArtifacts]) -> None:
    for scheme, run in no_moves_runs.items():
        assert run.metrics.success, scheme
        assert run.metrics.deliveries == 2, scheme
        assert run.metrics.failed_task_behaviors == 0, scheme


@pytest.mark.parametrize("scheme", ["active", "reactive"])
def test_no_moves_matches_the_oracle(no_moves_runs: dict[str, RunArtifacts], scheme: str) -> None:
    """Fresh, correct beliefs leave nothing to verify or search: the scheme runs the oracle's
    plan, so path and time are the oracle's."""
    oracle = no_moves_runs["oracle"].metrics
    m = no_moves_runs[scheme].metrics
    assert m.path_length_m == pytest.approx(oracle.path_length_m, rel=0.01)
    assert m.total_time_s == pytest.approx(oracle.total_time_s, rel=0.01)
    assert m.observations == {}
    assert m.replans == 0


def test_no_moves_accompanying_is_slower_but_not_longer(
    no_moves: Scenario, no_moves_runs: dict[str, RunArtifacts]
) -> None:
    """Accompanying verifies at the shelf before each fetch. The scan is taken from the access
    pose the robot stands at anyway, so its path is the oracle's; its time is one scan longer
    per fetch, and nothing else."""
    oracle = no_moves_runs["oracle"].metrics
    m = no_moves_runs["accompanying"].metrics
    fetches = len(no_moves.tasks)
    verify = make_domain(no_moves).observation_specs[ObservationKind.VERIFY]
    scans_s = fetches * verify.nominal_duration_s
    tick_s = no_moves.scheduling.tick_s
    assert m.path_length_m == pytest.approx(oracle.path_length_m, rel=0.01)
    assert m.observations == {"verify": fetches}
    assert m.verify_time_s == pytest.approx(scans_s, abs=tick_s)
    assert m.total_time_s - oracle.total_time_s == pytest.approx(scans_s, abs=tick_s)


# --- a book missing from its (stale) believed place -----------------------------------------------


def _failed_task_behaviors(run: RunArtifacts) -> list[tuple[str, tuple[str, ...]]]:
    records = [json.loads(line) for line in run.trace.splitlines()]
    return [
        (i.name, i.args) for i in behavior_intervals(records) if i.category == "task" and i.failed
    ]


def test_missing_book_reactive_fails_the_fetch_then_searches(
    missing_book_runs: dict[str, RunArtifacts],
) -> None:
    """Reactive trusts the stale belief, drives to shelf_a, fails the fetch there, and only
    then searches."""
    run = missing_book_runs["reactive"]
    assert run.metrics.failed_task_behaviors >= 1
    assert ("fetch", ("book_1", "shelf_a")) in _failed_task_behaviors(run)
    assert run.metrics.observations.get("search", 0) >= 1
    assert run.metrics.success and run.metrics.deliveries == 2


def test_missing_book_active_verifies_first_and_never_fails(
    missing_book_runs: dict[str, RunArtifacts],
) -> None:
    """Active verifies the stale belief on the way, finds it refuted, searches, and fetches
    book_1 where it truly is."""
    m = missing_book_runs["active"].metrics
    assert m.failed_task_behaviors == 0
    assert m.observations.get("verify", 0) >= 1
    assert m.observations.get("search", 0) >= 1
    assert m.success and m.deliveries == 2


def test_missing_book_order_of_the_schemes(missing_book_runs: dict[str, RunArtifacts]) -> None:
    """The paper's order: the oracle is the lower bound, active beats both baselines on path
    and on time. (On this small map the margins are small: shelf_a is close to the start.)"""
    m = {scheme: run.metrics for scheme, run in missing_book_runs.items()}
    for what in ("path_length_m", "total_time_s"):
        oracle, active = getattr(m["oracle"], what), getattr(m["active"], what)
        assert oracle < active, what
        assert active < getattr(m["reactive"], what), what
        assert active < getattr(m["accompanying"], what), what
