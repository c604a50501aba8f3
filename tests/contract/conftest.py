"""The contract suite's scenarios: each registered domain's packaged scenario, and a small
variant of it (two of its tasks and the objects they name) for runs that must be quick."""

from __future__ import annotations

from functools import cache
from typing import Any

import pytest

from activeobs.domain.facts import Fact
from activeobs.domains.registry import DOMAINS, make_domain
from activeobs.scenario import Scenario, check_scenario, load_scenario, packaged_scenarios


@cache
def packaged_for(domain: str) -> Scenario:
    """The packaged scenario of `domain`: every registered domain ships one."""
    for name in packaged_scenarios():
        scenario = load_scenario(name)
        if scenario.domain == domain:
            return scenario
    raise AssertionError(
        f"domain {domain!r} has no packaged scenario (activeobs/scenarios/*.yaml): the contract "
        "suite checks every registered domain on one"
    )


def small_variant(scenario: Scenario) -> Scenario:
    """`scenario` with its first and last tasks only, and only the objects they name: their
    priors, the scripted moves of them, and the random moves among them. The places (and so
    the floor plan) stay as they are. (A scenario's last task is often its hardest: the
    hospital's patient nobody has seen.)"""
    domain = make_domain(scenario)
    kept = tuple(dict.fromkeys((scenario.tasks[0], scenario.tasks[-1])))
    named = {o for text in kept for o in domain.goal_objects(Fact.parse(text))}
    data: dict[str, Any] = scenario.model_dump(by_alias=True)
    data["name"] = f"{scenario.name}_small"
    data["tasks"] = list(kept)
    data["objects"] = [o for o in data["objects"] if o["name"] in named]
    knowledge = data["knowledge"]
    knowledge["prior"] = [p for p in knowledge["prior"] if set(Fact.parse(p["fact"]).args) & named]
    movers = data["movers"]
    movers["events"] = [e for e in movers["events"] if e["object"] in named]
    stochastic = movers["stochastic"]
    if stochastic["objects"]:
        stochastic["objects"] = [o for o in stochastic["objects"] if o in named]
        if not stochastic["objects"]:
            stochastic["rate_per_s"] = 0.0
    small = Scenario.model_validate(data)
    problems = check_scenario(small)
    assert not problems, [str(p) for p in problems]
    return small


@cache
def small_for(domain: str) -> Scenario:
    return small_variant(packaged_for(domain))


DOMAIN_NAMES = DOMAINS.names()


@pytest.fixture(params=DOMAIN_NAMES)
def domain_name(request: pytest.FixtureRequest) -> str:
    return str(request.param)
