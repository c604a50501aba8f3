"""The contract suite: every registered domain, simulator, scheme and planner keeps its kind's
contract (activeobs.plugins), in the style of Gymnasium's check_env over its registry."""

from __future__ import annotations

import warnings
from functools import cache

import pytest

from activeobs.domains.registry import DOMAINS, domain_folder
from activeobs.experiments.random_worlds import random_library
from activeobs.experiments.run import RunContext, run_scenario
from activeobs.planning.engines import (
    PlannerUnavailableError,
    TaskPlanner,
    available_planners,
    make_planner,
    planner_names,
)
from activeobs.plugins import ContractWarning, check_backend, check_domain
from activeobs.scenario import Scenario
from activeobs.schemes.base import ObservationScheme
from activeobs.schemes.registry import SchemeRegistry, get_scheme
from activeobs.sim import registry as sims
from tests.contract.conftest import DOMAIN_NAMES, packaged_for, small_for

# The schemes the package registers (a fresh registry has them): other tests register doubles
# in the default one, such as a scheme that crashes on purpose.
SCHEMES = SchemeRegistry().names()
SIMULATORS = sims.names()
PLANNERS = planner_names()
RANDOM_SEEDS = (0, 1, 2)  # random libraries: walls, faults, a noisy camera, readers moving books


@cache
def random_world(seed: int) -> Scenario:
    return random_library(seed)


@pytest.fixture(autouse=True)
def _no_contract_warnings() -> None:
    """The package's own plugins are clean: a contract warning fails their test."""
    warnings.simplefilter("error", ContractWarning)


# -- the registries ----------------------------------------------------------------------------


def test_every_registry_has_its_builtins() -> None:
    assert set(DOMAIN_NAMES) >= {"library", "warehouse", "hospital"}
    assert "world" in SIMULATORS
    assert set(SCHEMES) >= {"active", "reactive", "accompanying", "oracle"}
    assert set(PLANNERS) >= {"fast-downward", "pyperplan"}


@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_every_registered_domain_has_its_files(name: str) -> None:
    folder = domain_folder(name)
    assert (folder / "domain.pddl").is_file() and (folder / "behaviors.yaml").is_file()
    assert isinstance(DOMAINS.get(name), str)


@pytest.mark.parametrize("name", SIMULATORS)
def test_every_registered_simulator_loads(name: str) -> None:
    assert callable(sims.DEFAULT_REGISTRY.get(name))


@pytest.mark.parametrize("name", SCHEMES)
def test_every_registered_scheme_builds(name: str) -> None:
    scheme = get_scheme(name)
    assert isinstance(scheme, ObservationScheme)
    assert scheme.name == name


@pytest.mark.parametrize("name", PLANNERS)
def test_every_registered_planner_builds_or_says_it_is_not_installed(name: str) -> None:
    try:
        planner = make_planner(name)
    except PlannerUnavailableError as exc:
        assert name not in available_planners()
        assert "not installed" in str(exc)
    else:
        assert isinstance(planner, TaskPlanner)
        assert planner.name == name


# -- domains, simulators -----------------------------------------------------------------------


@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_domain_contract_on_its_packaged_scenario(name: str) -> None:
    check_domain(name, packaged_for(name))


@pytest.mark.parametrize("domain", DOMAIN_NAMES)
@pytest.mark.parametrize("name", SIMULATORS)
def test_simulator_contract_on_each_domains_scenario(name: str, domain: str) -> None:
    check_backend(name, packaged_for(domain))


def test_simulator_contract_with_another_seed() -> None:
    check_backend("world", packaged_for("library"), seed=12345)


@pytest.mark.parametrize("seed", RANDOM_SEEDS)
def test_domain_contract_on_a_random_world(seed: int) -> None:
    scenario = random_world(seed)
    check_domain(scenario.domain, scenario)


@pytest.mark.parametrize("seed", RANDOM_SEEDS)
@pytest.mark.parametrize("name", SIMULATORS)
def test_simulator_contract_on_a_random_world(name: str, seed: int) -> None:
    check_backend(name, random_world(seed))


# -- schemes and planners on a small scenario of each domain -----------------------------------


@pytest.fixture(scope="module")
def contexts() -> dict[str, RunContext]:
    """One context per domain, shared by the schemes' runs (the planner's memo with them)."""
    return {name: RunContext.for_scenario(small_for(name)) for name in DOMAIN_NAMES}


@pytest.mark.parametrize("domain", DOMAIN_NAMES)
@pytest.mark.parametrize("scheme", SCHEMES)
def test_scheme_delivers_every_task(
    scheme: str, domain: str, contexts: dict[str, RunContext]
) -> None:
    scenario = small_for(domain)
    run = run_scenario(scenario, scheme, context=contexts[domain])
    m = run.metrics
    assert m.outcome == "succeeded", m.reason
    assert m.success and m.deliveries == len(scenario.tasks), m.reason
    assert not m.undone


@pytest.mark.parametrize("domain", DOMAIN_NAMES)
@pytest.mark.parametrize("planner", PLANNERS)
def test_planner_solves_a_small_problem(planner: str, domain: str) -> None:
    if planner not in available_planners():
        pytest.skip(f"{planner} is not installed here")
    check_domain(domain, small_for(domain), planner=make_planner(planner), timeout_s=60.0)
