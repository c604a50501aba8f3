"""Agents behind hosts give the same run as agents in-process, message for message."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from activeobs.core.clock import VirtualClock
from activeobs.experiments.run import RunContext, run_scenario
from activeobs.robot.skills import SkillFeedback
from activeobs.runtime import topics
from activeobs.runtime.agent import Agent, Ignore, TravelWatch
from activeobs.runtime.bus import InProcessBus
from activeobs.runtime.messages import (
    BehaviorEvent,
    Envelope,
    MessageError,
    ScheduleRelease,
    StepState,
    StepStatus,
)
from activeobs.runtime.remote import (
    MAX_DEFERRED,
    AgentHost,
    HoldBack,
    HostReply,
    HostRequest,
    LocalChannel,
    RemoteAgent,
    RemoteAgentError,
    Travel,
    decode_reply,
    decode_request,
    encode_request,
    hosted,
    state_only,
)
from activeobs.runtime.skill_server import SkillServer
from activeobs.scenario.schema import Scenario
from activeobs.world.pose import Pose2D


def _run_hosted(
    scenario: Scenario,
    scheme: str,
    context: RunContext,
    hold_back: HoldBack | None,
    *,
    travel: Travel | None = None,
    check_ignored: bool = False,
) -> tuple[bytes, list[RemoteAgent]]:
    remotes: list[RemoteAgent] = []

    def host(agents: list[Agent]) -> list[Agent]:
        out = hosted(
            agents,
            lambda a: isinstance(a, SkillServer),
            hold_back=hold_back,
            travel=travel,
            check_ignored=check_ignored,
        )
        remotes.extend(a for a in out if isinstance(a, RemoteAgent))
        return out

    run = run_scenario(scenario, scheme, context=context, host=host)
    assert run.metrics.success
    return run.trace, remotes


@pytest.mark.parametrize("scheme", ["active", "reactive"])
def test_hosted_agents_give_the_same_trace(library_scenario: Scenario, scheme: str) -> None:
    context = RunContext.for_scenario(library_scenario)
    local = run_scenario(library_scenario, scheme, context=context)
    remote = run_scenario(
        library_scenario,
        scheme,
        context=context,
        host=lambda agents: hosted(agents, lambda a: isinstance(a, SkillServer)),
    )
    assert remote.trace == local.trace
    assert remote.metrics == local.metrics


@pytest.mark.parametrize("scheme", ["active", "reactive", "accompanying"])
def test_held_back_robot_news_and_travel_watches_give_the_same_trace_in_fewer_calls(
    library_scenario: Scenario, scheme: str
) -> None:
    context = RunContext.for_scenario(library_scenario)
    local = run_scenario(library_scenario, scheme, context=context).trace
    every, one_by_one = _run_hosted(library_scenario, scheme, context, None)
    batched, held = _run_hosted(library_scenario, scheme, context, state_only)
    assert every == batched == local
    feedback_receivers = [a for a in held if a.deliveries_deferred]
    assert len(feedback_receivers) >= 2  # the robot's pose is watched by several agents
    calls_before = sum(a.calls_made for a in one_by_one)
    calls_after = sum(a.calls_made for a in held)
    # Every held-back delivery rode on a call the agent got anyway, or on a sync call of
    # its own when too many waited (an agent whose hints skip most of its calls). Without
    # state_only, agents still hold back what they called quiet.
    syncs = sum(a.syncs for a in held) - sum(a.syncs for a in one_by_one)
    robot_news = sum(a.deliveries_deferred for a in held) - sum(
        a.deliveries_deferred for a in one_by_one
    )
    assert robot_news > 0
    assert calls_after == calls_before - robot_news + syncs
    assert syncs <= sum(a.deliveries_deferred for a in held) // MAX_DEFERRED
    # With the map's travel times too: the ticks a travel watch rules out are not sent.
    watched, watching = _run_hosted(
        library_scenario, scheme, context, state_only, travel=context.services.travel_s
    )
    assert watched == local
    skipped = sum(a.ticks_watched for a in watching)
    assert sum(a.calls_made for a in watching) == calls_after - skipped
    if scheme == "active":  # its observations suspend navigations; the others' do not
        assert skipped > 0


class _Echo(Agent):
    def on_start(self) -> None:
        self.subscribe("ping", lambda e: self.publish("pong", e.payload))
        self.subscribe("boom", lambda e: 1 / 0)


def _wired(agent: Agent) -> tuple[InProcessBus, RemoteAgent]:
    clock = VirtualClock()
    bus = InProcessBus(clock)
    remote = RemoteAgent(agent.name, LocalChannel(AgentHost(agent)))
    remote.attach(bus, clock)
    remote.start()
    bus.dispatch()
    return bus, remote


def _feedback(t_s: float) -> SkillFeedback:
    from activeobs.world.pose import Pose2D

    return SkillFeedback("g", t_s, Pose2D(t_s, 0.0, 0.0), t_s, t_s)


def test_a_hosted_agent_publishes_under_its_own_name() -> None:
    bus, _ = _wired(_Echo("echo"))
    seen: list[str] = []
    bus.subscribe("pong", lambda e: seen.append(e.sender), subscriber="test")
    bus.publish("ping", ScheduleRelease("r", 0.0), sender="test")
    bus.dispatch()
    assert seen == ["echo"]


def test_an_exception_in_a_hosted_agent_names_it() -> None:
    bus, _ = _wired(_Echo("echo"))
    bus.publish("boom", ScheduleRelease("r", 0.0), sender="test")
    with pytest.raises(Exception, match=r"echo.*ZeroDivisionError"):
        bus.dispatch()


class _PoseKeeper(Agent):
    """Keeps the last feedback time; says it in waiting_for; publishes on ping."""

    def __init__(self, name: str, *, loud: bool = False, hinting: bool = False) -> None:
        super().__init__(name)
        self.seen: list[float] = []
        self._loud = loud
        self._hinting = hinting

    def on_start(self) -> None:
        self.subscribe("robot/feedback", self._on_feedback)
        self.subscribe("ping", lambda e: self.publish("pong", ScheduleRelease(str(self.seen), 0)))

    def _on_feedback(self, envelope: object) -> None:
        self.seen.append(self.now_s())
        if self._loud:
            self.publish("pong", ScheduleRelease("feedback", self.now_s()))

    def wants_idle(self) -> bool:
        return not (self._hinting and self.seen)

    def waiting_for(self) -> str:
        return f"{len(self.seen)} feedback seen"


def _publish_feedback(bus: InProcessBus, clock: VirtualClock, times: list[float]) -> None:
    from activeobs.robot.skills import NavigateGoal
    from activeobs.runtime.messages import BridgedFeedback

    for t in times:
        clock.advance_to(t)
        goal = NavigateGoal(pose=_feedback(t).pose)
        bus.publish("robot/feedback", BridgedFeedback(_feedback(t), goal), sender="robot")
        bus.dispatch()


def _wired_keeper(
    agent: _PoseKeeper, **kwargs: int
) -> tuple[InProcessBus, VirtualClock, RemoteAgent]:
    clock = VirtualClock()
    bus = InProcessBus(clock)
    host = AgentHost(agent)
    remote = RemoteAgent(agent.name, LocalChannel(host), hold_back=state_only, **kwargs)
    remote.attach(bus, clock)
    remote.start()
    bus.dispatch()
    return bus, clock, remote


def test_held_back_deliveries_reach_the_agent_at_their_own_times_before_its_next_call() -> None:
    keeper = _PoseKeeper("keeper")
    bus, clock, remote = _wired_keeper(keeper)
    _publish_feedback(bus, clock, [0.5, 1.0, 1.5])
    assert keeper.seen == []  # held back: no call yet
    assert remote.calls_made == 1  # start
    pongs: list[str] = []
    bus.subscribe("pong", lambda e: pongs.append(e.payload.request_id), subscriber="test")  # type: ignore[union-attr]
    clock.advance_to(2.0)
    bus.publish("ping", ScheduleRelease("r", 2.0), sender="test")
    bus.dispatch()
    assert keeper.seen == [0.5, 1.0, 1.5]  # each at the time it was delivered
    assert pongs == ["[0.5, 1.0, 1.5]"]  # and before the call that carried them
    assert remote.calls_made == 2


def test_the_words_of_an_agent_include_its_held_back_deliveries() -> None:
    keeper = _PoseKeeper("keeper")
    bus, clock, remote = _wired_keeper(keeper)
    _publish_feedback(bus, clock, [0.5, 1.0])
    assert remote.waiting_for() == "2 feedback seen"


def test_held_back_deliveries_are_sent_once_too_many_wait() -> None:
    keeper = _PoseKeeper("keeper")
    bus, clock, remote = _wired_keeper(keeper, max_deferred=3)
    _publish_feedback(bus, clock, [0.5, 1.0, 1.5, 2.0])
    assert keeper.seen == [0.5, 1.0, 1.5]
    assert remote.calls_made == 2  # start, and one sync for three


@pytest.mark.parametrize(
    ("keeper", "what"),
    [
        (_PoseKeeper("loud", loud=True), "published"),
        (_PoseKeeper("hinting", hinting=True), "changed its tick/idle hints"),
    ],
)
def test_a_held_back_delivery_that_is_not_state_only_fails_the_run(
    keeper: _PoseKeeper, what: str
) -> None:
    bus, clock, remote = _wired_keeper(keeper)
    _publish_feedback(bus, clock, [0.5])
    with pytest.raises(RemoteAgentError, match=rf"{keeper.name}.*DeferralError: it {what}"):
        remote.stop()


def test_only_news_of_the_robot_that_cannot_matter_to_the_receiver_is_held_back() -> None:
    from activeobs.robot.skills import NavigateGoal, SkillResult, SkillState
    from activeobs.runtime.messages import BridgedResult, Envelope, SkillStateUpdate

    def envelope(topic: str, payload: object) -> Envelope:
        return Envelope(topic, "robot", 1, 0.0, payload, "")  # type: ignore[arg-type]

    pose = _feedback(1.0).pose
    result = SkillResult("fetch#3", 1.0, SkillState.SUCCEEDED, "", pose, 1.0, 1.0)
    done = envelope("robot/result", BridgedResult(result, NavigateGoal(pose=pose)))
    moved = envelope("robot/state", SkillStateUpdate("fetch#3", SkillState.SUSPENDED, 1.0))
    assert not state_only(done, "fetch") and not state_only(moved, "fetch")  # its own goal
    assert state_only(done, "fetch_more") and state_only(moved, "scheduler")  # another's
    assert not state_only(envelope("knowledge/delta", ScheduleRelease("r", 0.0)), "fetch")


def test_a_repeated_call_gets_the_same_reply_without_running_twice() -> None:
    host = AgentHost(_Echo("echo"))
    start = encode_request(HostRequest(1, "start", 0.0))
    assert host.handle_bytes(start) == host.handle_bytes(start)
    assert len(host._bus.patterns) == 2  # started once, not twice


def test_a_call_out_of_order_is_refused_and_not_run() -> None:
    """As a restarted host without a journal would get: it must say so, not guess."""
    host = AgentHost(_Echo("echo"))
    reply = decode_reply(host.handle_bytes(encode_request(HostRequest(5, "idle", 0.0))))
    assert reply.call_id == 5
    assert "out of order" in reply.error and "expects call 1" in reply.error
    assert host.calls_handled == 0


def test_a_reply_to_another_call_is_not_taken() -> None:
    class Confused:
        def handle_bytes(self, data: bytes) -> bytes:
            from activeobs.runtime.remote import encode_reply

            return encode_reply(HostReply(7, "echo"))

        agent = _Echo("echo")

    channel = LocalChannel(Confused())  # type: ignore[arg-type]
    with pytest.raises(RemoteAgentError, match="the reply to call 7, not to call 1"):
        channel.begin(HostRequest(1, "start", 0.0))


def test_bad_host_requests_are_rejected() -> None:
    with pytest.raises(MessageError, match="undecodable"):
        decode_request(b"\x00\x01garbage")
    old = encode_request(HostRequest(1, "start", 0.0, schema_version=0))
    with pytest.raises(MessageError, match="schema version 0"):
        decode_request(old)
    host = AgentHost(_Echo("echo"))
    with pytest.raises(RemoteAgentError):
        remote = RemoteAgent("echo", LocalChannel(host))
        clock = VirtualClock()
        remote.attach(InProcessBus(clock), clock)
        remote._call("dance")


class _Periodic(Agent):
    """Acts in on_idle once per second of virtual time, and says when it will next."""

    def __init__(self) -> None:
        super().__init__("periodic")
        self.idles: list[float] = []
        self._next_s = 0.0

    def on_idle(self, now_s: float) -> None:
        if now_s >= self._next_s:
            self.idles.append(now_s)
            self._next_s = now_s + 1.0

    def next_idle_s(self) -> float | None:
        return self._next_s


def test_no_idle_call_before_the_time_the_agent_said() -> None:
    agent = _Periodic()
    clock = VirtualClock()
    bus = InProcessBus(clock)
    remote = RemoteAgent(agent.name, LocalChannel(AgentHost(agent)))
    remote.attach(bus, clock)
    remote.start()
    for step in range(31):  # 3 s in steps of 0.1 s
        clock.advance_to(step / 10)
        remote.idle(clock.now_s())
    assert agent.idles == [0.0, 1.0, 2.0, 3.0]
    assert remote.calls_made == 1 + 4  # start, then only the idle calls that act


@pytest.mark.parametrize("name", ["warehouse", "hospital"])
def test_hints_and_held_back_news_keep_the_trace_of_other_scenarios(name: str) -> None:
    # The hints skip calls on every kind of scenario; a late one would change the trace.
    from activeobs.scenario import load_scenario

    scenario = load_scenario(name)
    context = RunContext.for_scenario(scenario)
    local = run_scenario(scenario, "active", context=context).trace
    remote, _ = _run_hosted(scenario, "active", context, state_only)
    assert remote == local
    # The scheduler's travel watch too, read on a map of its own (the launcher's case); and
    # the deliveries agents say they ignore sent held back, for the host to check.
    fresh = RunContext.for_scenario(scenario)
    watched, remotes = _run_hosted(
        scenario, "active", context, state_only, travel=fresh.services.travel_s, check_ignored=True
    )
    assert watched == local
    if name == "warehouse":  # observations there suspend drives: the watch has work
        assert sum(a.ticks_watched for a in remotes if a.name == "scheduler") > 100
        # ... and the pauses of a suspended step reach task decision only held back
        assert sum(a.deliveries_ignored for a in remotes if a.name == "task_decision") > 100


class _Watcher(Agent):
    """Ticks count; a watch on (10, 0) due at 30 s; the pose from robot/feedback."""

    def __init__(self, *, moving_watch: bool = False) -> None:
        super().__init__("watcher")
        self.ticks: list[float] = []
        self._moving_watch = moving_watch
        self._feedback = 0

    def on_start(self) -> None:
        self.subscribe("robot/feedback", self._on_feedback)

    def _on_feedback(self, envelope: object) -> None:
        self._feedback += 1

    def on_tick(self, now_s: float) -> None:
        self.ticks.append(now_s)

    def tick_watch(self) -> TravelWatch | None:
        due = 30.0 + (self._feedback if self._moving_watch else 0)
        return TravelWatch(Pose2D(10.0, 0.0, 0.0), due)


def _straight_line(start: Pose2D, goal: Pose2D) -> float:
    return start.distance_to(goal)  # 1 m/s


def _watched(agent: _Watcher) -> tuple[InProcessBus, VirtualClock, RemoteAgent]:
    """`agent` hosted, started, its ticks judged on straight-line travel times."""
    clock = VirtualClock()
    bus = InProcessBus(clock)
    remote = RemoteAgent(
        agent.name, LocalChannel(AgentHost(agent)), hold_back=state_only, travel=_straight_line
    )
    remote.attach(bus, clock)
    remote.start()
    return bus, clock, remote


def test_a_tick_is_sent_only_once_the_travel_watch_is_due_within_its_margin() -> None:
    agent = _Watcher()
    bus, clock, remote = _watched(agent)
    remote.tick(0.0)  # no pose heard yet: the tick is sent
    times = [step / 2 for step in range(1, 81)]
    for t in times:
        _publish_feedback(bus, clock, [t])  # the robot at x = t, held back
        remote.tick(t)
    # Due within the margin once t + |10 - t| + 1 >= 30: from t = 19.5 s.
    assert agent.ticks == [0.0, *(t for t in times if t >= 19.5)]
    assert remote.ticks_watched == sum(1 for t in times if t < 19.5) == 38
    assert agent._feedback == 80  # every held-back delivery reached it, skipped ticks or not


def test_a_held_back_delivery_that_changes_the_travel_watch_fails_the_run() -> None:
    bus, clock, remote = _watched(_Watcher(moving_watch=True))
    _publish_feedback(bus, clock, [1.0])  # held back; its handler moves the watch
    with pytest.raises(RemoteAgentError, match="changed its tick/idle hints"):
        remote.waiting_for()  # sends what was held back


# --- deliveries an agent ignores --------------------------------------------------------------


class _Recording:
    """A LocalChannel that keeps every request it carried."""

    def __init__(self, host: AgentHost) -> None:
        self._inner = LocalChannel(host)
        self.requests: list[HostRequest] = []

    def begin(self, request: HostRequest) -> Callable[[], HostReply]:
        self.requests.append(request)
        return self._inner.begin(request)


def _sent_envelopes(channel: _Recording) -> list[Envelope]:
    """Every envelope the host got: delivered on its own or held back."""
    out: list[Envelope] = []
    for request in channel.requests:
        out.extend(d.envelope for d in request.deferred)
        if request.kind == "deliver" and request.envelope is not None:
            out.append(request.envelope)
    return out


def _run_recorded(
    scenario: Scenario, context: RunContext, *, check_ignored: bool
) -> tuple[bytes, dict[str, tuple[RemoteAgent, _Recording]]]:
    remotes: dict[str, tuple[RemoteAgent, _Recording]] = {}

    def host(agents: list[Agent]) -> list[Agent]:
        out: list[Agent] = []
        for agent in agents:
            if isinstance(agent, SkillServer):
                out.append(agent)
                continue
            channel = _Recording(AgentHost(agent))
            remote = RemoteAgent(
                agent.name, channel, hold_back=state_only, check_ignored=check_ignored
            )
            remotes[agent.name] = (remote, channel)
            out.append(remote)
        return out

    run = run_scenario(scenario, "active", context=context, host=host)
    assert run.metrics.success
    return run.trace, remotes


def _task_behavior_events(envelopes: list[Envelope]) -> list[Envelope]:
    return [
        e
        for e in envelopes
        if e.topic == topics.TRACE_BEHAVIOR
        and isinstance(e.payload, BehaviorEvent)
        and e.payload.category == "task"
    ]


def test_deliveries_an_agent_ignores_are_never_sent_and_the_trace_is_the_same(
    library_scenario: Scenario,
) -> None:
    context = RunContext.for_scenario(library_scenario)
    local = run_scenario(library_scenario, "active", context=context).trace
    trace, remotes = _run_recorded(library_scenario, context, check_ignored=False)
    assert trace == local
    observers = [name for name in remotes if name.startswith("observation_exec.")]
    assert len(observers) == 2
    for name in observers:
        remote, channel = remotes[name]
        assert remote.deliveries_ignored > 0
        assert _task_behavior_events(_sent_envelopes(channel)) == []
    # Task decision has nothing to do for a step suspended or resumed: none is sent to it.
    remote, channel = remotes["task_decision"]
    assert remote.deliveries_ignored > 0
    paused = {StepState.SUSPENDED, StepState.RESUMED}
    statuses = [e.payload for e in _sent_envelopes(channel) if isinstance(e.payload, StepStatus)]
    assert statuses and not [s for s in statuses if s.state in paused]
    # Agents that declare nothing get everything they subscribed to.
    declaring = {*observers, "task_decision"}
    assert all(r.deliveries_ignored == 0 for n, (r, _) in remotes.items() if n not in declaring)


def test_checked_ignored_deliveries_reach_the_host_held_back_and_change_nothing(
    library_scenario: Scenario,
) -> None:
    context = RunContext.for_scenario(library_scenario)
    unchecked, _ = _run_recorded(library_scenario, context, check_ignored=False)
    checked, remotes = _run_recorded(library_scenario, context, check_ignored=True)
    assert checked == unchecked
    remote, channel = remotes["observation_exec.search"]
    assert remote.deliveries_ignored > 0
    held = [e for r in channel.requests for e in (d.envelope for d in r.deferred)]
    assert len(_task_behavior_events(held)) > 0
    assert _task_behavior_events(_sent_envelopes(channel)) == _task_behavior_events(held)


class _Ignorer(Agent):
    """Says it ignores pings of a kind; `honest=False`: it answers them all the same."""

    def __init__(self, name: str, *, honest: bool, pattern: str = "ping") -> None:
        super().__init__(name)
        self._honest = honest
        self._rule = Ignore(pattern, "request_id", ("noise",))
        self.seen: list[str] = []

    def on_start(self) -> None:
        self.on_payload("ping", ScheduleRelease, self._on_ping)

    def ignored_deliveries(self) -> tuple[Ignore, ...]:
        return (self._rule,)

    def _on_ping(self, ping: ScheduleRelease) -> None:
        if self._honest and self._rule.ignores(ping):
            return
        self.seen.append(ping.request_id)
        self.publish("pong", ping)


def _wired_ignorer(agent: _Ignorer, *, check: bool) -> tuple[InProcessBus, RemoteAgent]:
    clock = VirtualClock()
    bus = InProcessBus(clock)
    remote = RemoteAgent(agent.name, LocalChannel(AgentHost(agent)), check_ignored=check)
    remote.attach(bus, clock)
    remote.start()
    bus.dispatch()
    return bus, remote


def test_an_ignored_delivery_makes_no_call() -> None:
    agent = _Ignorer("ignorer", honest=True)
    bus, remote = _wired_ignorer(agent, check=False)
    for request_id in ("noise", "real", "noise"):
        bus.publish("ping", ScheduleRelease(request_id, 0.0), sender="test")
        bus.dispatch()
    assert agent.seen == ["real"]
    assert remote.calls_made == 2  # start and "real"
    assert remote.deliveries_ignored == 2


def test_a_wrong_ignore_rule_fails_the_run_when_checked() -> None:
    bus, remote = _wired_ignorer(_Ignorer("liar", honest=False), check=True)
    bus.publish("ping", ScheduleRelease("noise", 0.0), sender="test")
    bus.dispatch()
    with pytest.raises(RemoteAgentError, match=r"liar.*DeferralError: it published"):
        remote.stop()


def test_an_ignore_rule_for_a_topic_not_subscribed_to_fails_the_start() -> None:
    with pytest.raises(RemoteAgentError, match=r"ignores deliveries on 'pong'"):
        _wired_ignorer(_Ignorer("confused", honest=True, pattern="pong"), check=False)


def test_ignore_rules_read_the_payload_alone() -> None:
    drop = Ignore("t", "request_id", ("a", "b"))
    keep = Ignore("t", "request_id", ("a",), keep=True)
    assert drop.ignores(ScheduleRelease("a", 0.0)) and not drop.ignores(ScheduleRelease("c", 0.0))
    assert keep.ignores(ScheduleRelease("c", 0.0)) and not keep.ignores(ScheduleRelease("a", 0.0))
    assert not keep.ignores(object())  # no such field: the handler decides


# --- quiet subscriptions ----------------------------------------------------------------------


class _Napper(Agent):
    """Notes pings while asleep (quiet), answers them awake; `liar`: answers them asleep too.
    A wake-up message wakes it."""

    def __init__(self, name: str, *, liar: bool = False) -> None:
        super().__init__(name)
        self.awake = False
        self.noted: list[tuple[str, float]] = []
        self._liar = liar

    def on_start(self) -> None:
        self.on_payload("ping", ScheduleRelease, self._on_ping)
        self.on_payload("wake", ScheduleRelease, self._on_wake)

    def quiet_subscriptions(self) -> frozenset[str]:
        return frozenset() if self.awake else frozenset({"ping"})

    def _on_ping(self, ping: ScheduleRelease) -> None:
        self.noted.append((ping.request_id, self.now_s()))
        if self.awake or self._liar:
            self.publish("pong", ping)

    def _on_wake(self, wake: ScheduleRelease) -> None:
        self.awake = True
        self.publish("pong", ScheduleRelease(f"awake after {len(self.noted)}", self.now_s()))


def test_deliveries_on_a_quiet_subscription_wait_for_the_next_call() -> None:
    napper = _Napper("napper")
    clock = VirtualClock()
    bus = InProcessBus(clock)
    remote = RemoteAgent(napper.name, LocalChannel(AgentHost(napper)))
    remote.attach(bus, clock)
    remote.start()
    bus.dispatch()
    pongs: list[str] = []
    bus.subscribe("pong", lambda e: pongs.append(e.payload.request_id), subscriber="test")  # type: ignore[union-attr]
    for t, request_id in ((0.5, "a"), (1.0, "b")):
        clock.advance_to(t)
        bus.publish("ping", ScheduleRelease(request_id, t), sender="test")
        bus.dispatch()
    assert napper.noted == [] and remote.calls_made == 1  # held back
    clock.advance_to(2.0)
    bus.publish("wake", ScheduleRelease("w", 2.0), sender="test")
    bus.dispatch()
    assert napper.noted == [("a", 0.5), ("b", 1.0)]  # at their own times, before the wake-up
    assert pongs == ["awake after 2"]
    bus.publish("ping", ScheduleRelease("c", 2.0), sender="test")  # awake: not quiet any more
    bus.dispatch()
    assert pongs == ["awake after 2", "c"] and remote.calls_made == 3


def test_a_quiet_subscription_whose_handler_publishes_fails_the_run() -> None:
    napper = _Napper("liar", liar=True)
    clock = VirtualClock()
    bus = InProcessBus(clock)
    remote = RemoteAgent(napper.name, LocalChannel(AgentHost(napper)))
    remote.attach(bus, clock)
    remote.start()
    bus.dispatch()
    bus.publish("ping", ScheduleRelease("a", 0.0), sender="test")
    bus.dispatch()
    with pytest.raises(RemoteAgentError, match=r"liar.*DeferralError: it published"):
        remote.stop()
