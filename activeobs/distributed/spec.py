"""What every process of a distributed run must agree on, as one JSON file."""

from __future__ import annotations

from functools import cache
from typing import TYPE_CHECKING

import msgspec

from activeobs.experiments.run import RunContext, build_agents, initial_knowledge
from activeobs.runtime.agent import Agent
from activeobs.runtime.skill_server import SkillServer
from activeobs.scenario.schema import Scenario
from activeobs.schemes.registry import get_scheme
from activeobs.sim.registry import make

if TYPE_CHECKING:
    import zenoh


class LaunchSpec(msgspec.Struct, frozen=True):
    scenario_json: str
    scheme: str
    seed: int
    site: str = "site"
    robot: str = "robot"
    endpoint: str = "tcp/127.0.0.1:7447"  # where the runtime's process listens
    store_dir: str = "."
    exit_with_parent: bool = True

    def scenario(self) -> Scenario:
        return _scenario(self.scenario_json)


@cache
def _scenario(text: str) -> Scenario:
    return Scenario.model_validate_json(text)


def all_agents(spec: LaunchSpec) -> list[Agent]:
    """The agents of the run, built exactly as the in-process run builds them."""
    scenario = spec.scenario()
    scheme = get_scheme(spec.scheme)
    sim = make("library", scenario)
    sim.reset(seed=spec.seed)
    kb = initial_knowledge(scenario, scheme, sim.ground_truth.book_places())
    return build_agents(scenario, scheme, RunContext.for_scenario(scenario), kb, SkillServer(sim))


def build_named_agent(spec: LaunchSpec, name: str) -> Agent:
    agents = {a.name: a for a in all_agents(spec)}
    if name not in agents:
        raise SystemExit(f"no agent named {name!r}; agents: {', '.join(agents)}")
    return agents[name]


def zenoh_config(spec: LaunchSpec, *, listen: bool) -> zenoh.Config:
    """Peer mode, multicast scouting off, loopback unless the endpoint says otherwise."""
    import zenoh  # only distributed runs need it

    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("scouting/multicast/enabled", "false")
    key = "listen/endpoints" if listen else "connect/endpoints"
    conf.insert_json5(key, f'["{spec.endpoint}"]')
    return conf
