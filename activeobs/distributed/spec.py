"""What every process of a distributed run must agree on, as one JSON file.

Importing this module is cheap: an agent's process imports what its own agent needs, when it
builds it, and nothing else (no simulator, no planner for the knowledge agent).
"""

from __future__ import annotations

from functools import cache
from typing import TYPE_CHECKING

import msgspec

if TYPE_CHECKING:
    from activeobs.experiments.run import AgentBuilder
    from activeobs.knowledge.base import KnowledgeBase
    from activeobs.runtime.agent import Agent
    from activeobs.runtime.skill_server import SkillServer
    from activeobs.scenario.schema import Scenario
    from activeobs.sim.backend import SimBackend
    from activeobs.transport.config import TransportConfig

ROBOT = "robot"  # the robot bridge: it stays with the simulator, in the launcher


class LaunchSpec(msgspec.Struct, frozen=True):
    scenario_json: str
    scheme: str
    seed: int
    site: str = "site"
    robot: str = "robot"
    endpoint: str = "tcp/127.0.0.1:7447"  # where the runtime's process listens
    store_dir: str = "."  # each agent's call journal, `<agent>.sqlite`
    exit_with_parent: bool = True
    transport_file: str = ""  # a transport config (TLS, auth); empty: plain loopback TCP
    run_id: str = ""  # a journal written for another run is not replayed

    def scenario(self) -> Scenario:
        return _scenario(self.scenario_json)


@cache
def _scenario(text: str) -> Scenario:
    from activeobs.scenario.schema import Scenario

    return Scenario.model_validate_json(text)


def agent_builder(spec: LaunchSpec) -> AgentBuilder:
    """The agents of the run, built exactly as the in-process run builds them; the simulator
    only if an agent needs it (the robot bridge, or the oracle's knowledge)."""
    from activeobs.experiments.run import AgentBuilder, RunContext, initial_knowledge
    from activeobs.schemes.registry import get_scheme

    scenario = spec.scenario()
    scheme = get_scheme(spec.scheme)
    context = RunContext.for_scenario(scenario)

    @cache
    def sim() -> SimBackend:
        from activeobs.sim.registry import make

        backend = make(scenario.simulator, scenario)
        backend.reset(seed=spec.seed)
        return backend

    def knowledge() -> KnowledgeBase:
        # Only the oracle's knowledge comes from the simulator's ground truth.
        places = sim().ground_truth.object_places() if scheme.reads_ground_truth else {}
        return initial_knowledge(scenario, scheme, context, places)

    def robot() -> SkillServer:
        from activeobs.runtime.skill_server import SkillServer

        return SkillServer(sim())

    return AgentBuilder(scenario, scheme, context, knowledge=knowledge, robot=robot)


def hosted_agent_names(spec: LaunchSpec) -> tuple[str, ...]:
    """The agents that run in processes of their own: every one but the robot bridge."""
    return tuple(n for n in agent_builder(spec).names() if n != ROBOT)


def build_named_agent(spec: LaunchSpec, name: str) -> Agent:
    return agent_builder(spec).build(name)


def transport_config(
    spec: LaunchSpec, *, listen: bool, transport_file: str = ""
) -> TransportConfig:
    """The launcher listens on the spec's endpoint, agents connect to it; everything else
    (TLS, authentication, scouting) comes from the transport config file, if any."""
    from activeobs.transport.config import TransportConfig, load_transport_config

    path = transport_file or spec.transport_file
    base = load_transport_config(path) if path else TransportConfig()
    fields = {name: getattr(base, name) for name in type(base).model_fields}
    fields["listen"] = (spec.endpoint,) if listen else ()
    fields["connect"] = () if listen else (spec.endpoint,)
    return TransportConfig.model_validate(fields)
