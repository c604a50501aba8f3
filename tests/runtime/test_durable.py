"""The knowledge agent survives a restart mid-run without losing a fact."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from activeobs.agents.knowledge import KnowledgeAgent
from activeobs.distributed.durable import DurableKnowledgeHost
from activeobs.experiments.run import RunContext, run_scenario
from activeobs.knowledge.base import KnowledgeBase
from activeobs.knowledge.decay import DecayModel
from activeobs.knowledge.store import KnowledgeStore
from activeobs.runtime.agent import Agent
from activeobs.runtime.remote import AgentHost, RemoteAgent
from activeobs.scenario.schema import Scenario


class CrashingChannel:
    """Hosts the knowledge agent durably and kills its host after `crash_after` calls; the next
    call goes to a new host opened from the same store, and the lost call is sent again."""

    def __init__(
        self, template: KnowledgeAgent, store_path: Path, decay: DecayModel, crash_after: int
    ) -> None:
        self._template = template
        self._path = store_path
        self._decay = decay
        self._crash_after = crash_after
        self._calls = 0
        self.restarts = 0
        self.host: DurableKnowledgeHost = self._open()

    def _make(self, kb: KnowledgeBase | None) -> KnowledgeAgent:
        t = self._template
        return t if kb is None else t.with_base(kb)

    def _open(self) -> DurableKnowledgeHost:
        return DurableKnowledgeHost.open(self._make, KnowledgeStore(self._path), self._decay)

    def begin(self, data: bytes) -> Callable[[], bytes]:
        reply = self.call(data)
        return lambda: reply

    def call(self, data: bytes) -> bytes:
        self._calls += 1
        reply = self.host.handle_bytes(data)
        if self._calls == self._crash_after:
            # The process dies after saving but before its reply arrives: a new one takes over
            # and the runtime sends the same call again.
            self.host = self._open()
            self.restarts += 1
            assert self.host.resumed
            again = self.host.handle_bytes(data)
            assert again == reply
        return reply


@pytest.mark.parametrize("crash_after", [2, 6, 10])
def test_killing_the_knowledge_agent_mid_run_loses_nothing(
    library_scenario: Scenario, tmp_path: Path, crash_after: int
) -> None:
    context = RunContext.for_scenario(library_scenario)
    decay = context.decay()
    expected = run_scenario(library_scenario, "active", context=context)
    channels: list[CrashingChannel] = []

    def host(agents: list[Agent]) -> list[Agent]:
        out: list[Agent] = []
        for agent in agents:
            if isinstance(agent, KnowledgeAgent):
                channel = CrashingChannel(
                    agent, tmp_path / "kb.sqlite", decay, crash_after=crash_after
                )
                channels.append(channel)
                out.append(RemoteAgent(agent.name, channel))
            else:
                out.append(agent)
        return out

    run = run_scenario(library_scenario, "active", context=context, host=host)
    assert channels[0].restarts == 1
    assert run.metrics.success and run.metrics.deliveries == 3
    # The successor had every fact with its history: the run is the one without the crash.
    assert run.trace == expected.trace
    restored = KnowledgeStore(tmp_path / "kb.sqlite").load(decay)
    assert restored is not None
    final_kb = channels[0].host._knowledge.kb
    assert restored.beliefs() == final_kb.beliefs()
    assert restored.history() == final_kb.history()


def test_a_fresh_store_starts_a_fresh_host(tmp_path: Path, library_scenario: Scenario) -> None:
    decay = RunContext.for_scenario(library_scenario).decay()
    store = KnowledgeStore(tmp_path / "new.sqlite")
    host = DurableKnowledgeHost.open(
        lambda kb: KnowledgeAgent(
            kb or KnowledgeBase(decay), threshold=0.6, locators={}, watched_objects=()
        ),
        store,
        decay,
    )
    assert not host.resumed
    assert isinstance(host, AgentHost)
