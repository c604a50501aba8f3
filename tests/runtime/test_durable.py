"""Any agent survives its host being killed: the successor replays the journaled calls.

In-process and fast: a `CrashingChannel` "kills" a host at chosen calls (before it handles the
call, or after it journaled it but before the reply left) and opens a successor on the same
journal, as a restarted process would. `tests/distributed` does the same with real processes.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import ClassVar

import pytest

from activeobs.experiments.run import AgentBuilder, RunContext, initial_knowledge, run_scenario
from activeobs.planning.engines import make_planner
from activeobs.runtime.agent import Agent
from activeobs.runtime.durable import CallJournal, JournalBusyError, durable_host
from activeobs.runtime.messages import ScheduleRelease
from activeobs.runtime.remote import (
    AgentHost,
    HostReply,
    HostRequest,
    RemoteAgent,
    ReplayError,
    decode_reply,
    encode_request,
    state_only,
)
from activeobs.runtime.skill_server import SkillServer
from activeobs.scenario.schema import Scenario
from activeobs.schemes.registry import get_scheme

BEFORE, AFTER = "before", "after"  # killed before handling a call / after journaling it


class CrashingChannel:
    """Hosts one agent with a journal; at the calls in `crash_at` the host dies and a successor
    (a fresh agent, same journal) takes over, and the call is sent again."""

    def __init__(
        self, make_agent: Callable[[], Agent], path: Path, crash_at: dict[int, str]
    ) -> None:
        self._make_agent = make_agent
        self._path = path
        self._crash_at = crash_at
        self._journal = CallJournal(path, run_id="run", agent="?")
        self.host = durable_host(make_agent(), self._journal)
        self.replayed: list[int] = []  # calls each successor replayed

    def _successor(self) -> None:
        self._journal.close()  # the dead process's lock goes with it
        self._journal = CallJournal(self._path, run_id="run", agent="?")
        self.host = durable_host(self._make_agent(), self._journal)
        self.replayed.append(self.host.calls_handled)

    def begin(self, request: HostRequest) -> Callable[[], HostReply]:
        data = encode_request(request)
        phase = self._crash_at.get(request.call_id)
        if phase == BEFORE:
            self._successor()
        reply = self.host.handle_bytes(data)
        if phase == AFTER:
            self._successor()
            assert self.host.handle_bytes(data) == reply  # the saved reply, not a second run
        decoded = decode_reply(reply)
        return lambda: decoded


def _builder(scenario: Scenario, context: RunContext) -> AgentBuilder:
    scheme = get_scheme("active")
    return AgentBuilder(
        scenario,
        scheme,
        context,
        knowledge=lambda: initial_knowledge(scenario, scheme, context, {}),
        robot=lambda: pytest.fail("the robot stays with the simulator"),
    )


# Every agent killed at least once, at different calls and in both ways; knowledge twice in a
# row (its successor dies at the very next call, before handling it).
CRASHES: dict[str, dict[int, str]] = {
    "knowledge": {4: AFTER, 5: BEFORE},
    "task_decision": {9: BEFORE, 20: AFTER},
    "observation_decision": {6: AFTER},
    "scheduler": {40: BEFORE},
    "observation_exec.search": {60: AFTER},
    "observation_exec.verify": {40: BEFORE},
    "task_exec.goto_shelf": {5: AFTER},
    "task_exec.goto_table": {12: BEFORE},
    "task_exec.fetch": {8: AFTER},
    "task_exec.place": {10: BEFORE},
}


def test_every_agent_killed_mid_run_comes_back_with_its_state(
    library_scenario: Scenario, tmp_path: Path
) -> None:
    shared = RunContext.for_scenario(library_scenario)
    expected = run_scenario(library_scenario, "active", context=shared)
    channels: dict[str, CrashingChannel] = {}

    def fresh(name: str) -> Callable[[], Agent]:
        # As a new process: a planner and plan memo of its own; the map and domain are data.
        def make() -> Agent:
            context = RunContext(
                library_scenario,
                services=shared.services,
                domain=shared.domain,
                planner=make_planner("fast-downward"),
            )
            return _builder(library_scenario, context).build(name)

        return make

    def host(agents: list[Agent]) -> list[Agent]:
        out: list[Agent] = []
        for agent in agents:
            if isinstance(agent, SkillServer):
                out.append(agent)
                continue
            channel = CrashingChannel(
                fresh(agent.name), tmp_path / f"{agent.name}.sqlite", CRASHES[agent.name]
            )
            channels[agent.name] = channel
            out.append(RemoteAgent(agent.name, channel, hold_back=state_only))
        return out

    run = run_scenario(library_scenario, "active", context=shared, host=host)
    assert run.outcome.reason == expected.outcome.reason
    assert run.trace == expected.trace  # nothing lost, nothing done twice
    for name, crashes in CRASHES.items():
        channel = channels[name]
        assert len(channel.replayed) == len(crashes), name
        # The successors replayed every call before the crash (and, after it, that one too).
        wanted = [c if phase == AFTER else c - 1 for c, phase in sorted(crashes.items())]
        assert channel.replayed == wanted, name


class _Counter(Agent):
    """Publishes how many pings it has seen; `shared` makes it depend on a global."""

    shared: ClassVar[list[int]] = [0]

    def __init__(self, name: str = "counter", *, deterministic: bool = True) -> None:
        super().__init__(name)
        self._seen = 0
        self._deterministic = deterministic

    def on_start(self) -> None:
        self.subscribe("ping", self._on_ping)

    def _on_ping(self, envelope: object) -> None:
        self._seen += 1
        if not self._deterministic:
            _Counter.shared[0] += 1
        count = self._seen if self._deterministic else _Counter.shared[0]
        self.publish("count", ScheduleRelease(str(count), 0.0))


def _calls(host: AgentHost, first: int, last: int) -> list[bytes]:
    from activeobs.runtime.messages import Envelope

    replies = []
    for call_id in range(first, last + 1):
        if call_id == 1:
            request = HostRequest(1, "start", 0.0)
        else:
            ping = Envelope("ping", "test", call_id, 0.0, ScheduleRelease("p", 0.0))
            request = HostRequest(call_id, "deliver", 0.0, envelope=ping, subscription=0)
        replies.append(host.handle_bytes(encode_request(request)))
    return replies


def test_a_successor_answers_like_its_predecessor(tmp_path: Path) -> None:
    journal = CallJournal(tmp_path / "j.sqlite", run_id="r", agent="counter")
    first = _calls(durable_host(_Counter(), journal), 1, 3)
    journal.close()
    successor = durable_host(_Counter(), CallJournal(tmp_path / "j.sqlite", run_id="r", agent="c"))
    assert successor.calls_handled == 3
    assert _calls(successor, 3, 4)[0] == first[2]  # the repeated call: the saved reply
    assert decode_reply(_calls(successor, 5, 5)[0]).outbox[0].payload == ScheduleRelease("4", 0.0)


def test_a_journal_of_another_run_is_not_replayed(tmp_path: Path) -> None:
    journal = CallJournal(tmp_path / "j.sqlite", run_id="first", agent="counter")
    _calls(durable_host(_Counter(), journal), 1, 3)
    journal.close()
    fresh = durable_host(_Counter(), CallJournal(tmp_path / "j.sqlite", run_id="second", agent="c"))
    assert fresh.calls_handled == 0


def test_a_second_live_host_cannot_take_the_journal(tmp_path: Path) -> None:
    holder = CallJournal(tmp_path / "j.sqlite", run_id="r", agent="counter")
    with pytest.raises(JournalBusyError, match="held by another process"):
        CallJournal(tmp_path / "j.sqlite", run_id="r", agent="counter", busy_timeout_s=0.1)
    holder.close()
    CallJournal(tmp_path / "j.sqlite", run_id="r", agent="counter").close()


def test_a_successor_that_cannot_rebuild_the_state_refuses_to_serve(tmp_path: Path) -> None:
    journal = CallJournal(tmp_path / "j.sqlite", run_id="r", agent="counter")
    _calls(durable_host(_Counter(deterministic=False), journal), 1, 3)
    journal.close()
    with pytest.raises(ReplayError, match="replaying call 2 gave another reply"):
        durable_host(
            _Counter(deterministic=False), CallJournal(tmp_path / "j.sqlite", run_id="r", agent="c")
        )
