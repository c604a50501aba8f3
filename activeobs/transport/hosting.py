"""Agent hosts over Zenoh: the lockstep calls of `activeobs.runtime.remote` as queries.

    activeobs/<site>/<robot>/host/<agent>                the host's queryable: one query per call
    activeobs/<site>/<robot>/host/<agent>/<incarnation>  its liveliness token

Every start of an agent's process is an *incarnation*, named by whoever starts it (the launcher
numbers them; `activeobs agent` picks a random name). The token names the incarnation, and so
does every reply (as its zenoh attachment): the runtime knows which process answered, and a
token that disappears says which process is gone, never just "an agent named X". (A late
DELETE of a killed predecessor's token once passed for its successor's death.)

The runtime queries every matching queryable and takes the first reply that decodes, answers
this very call and comes from an acceptable incarnation; other replies are rejected (counted
and reported, not used). No acceptable reply (the host died, timed out, or only sent garbage)
is a `HostFailedError`: the caller restarts the host and repeats the call.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import zenoh

from activeobs.runtime.messages import MessageError
from activeobs.runtime.remote import (
    AgentHost,
    HostReply,
    HostRequest,
    HostService,
    check_reply,
    decode_reply,
)
from activeobs.transport.config import TransportConfig

HOST = "host"
POLL_S = 0.05  # how often a wait for a token looks at whether its host is still there
RESEND_PAUSE_S = 0.01  # before sending again a query that found no host to go to


def host_key(site: str, robot: str, agent: str) -> str:
    return f"activeobs/{site}/{robot}/{HOST}/{agent}"


def token_key(site: str, robot: str, agent: str, incarnation: str) -> str:
    return f"{host_key(site, robot, agent)}/{incarnation}"


def host_querier(session: zenoh.Session, key: str, timeout_s: float) -> zenoh.Querier:
    """What sends the calls to the hosts on `key`: every one of them, every reply kept."""
    return session.declare_querier(
        key,
        target=zenoh.QueryTarget.ALL,
        consolidation=zenoh.ConsolidationMode.NONE,
        timeout=timeout_s,
    )


class HostFailedError(Exception):
    """The host did not answer this call acceptably: restart it (or wait for it) and repeat."""


class ZenohHostServer:
    """Serves one agent's host on its key (a queryable), and announces this incarnation's
    liveliness. A call the host fails (see `HostService`) is answered with a zenoh error.
    With `queries=False` it only announces (the calls come another way, a call socket)."""

    def __init__(
        self,
        session: zenoh.Session,
        site: str,
        robot: str,
        host: AgentHost | HostService,
        *,
        incarnation: str,
        queries: bool = True,
    ) -> None:
        self.service = host if isinstance(host, HostService) else HostService(host)
        self._attachment = incarnation.encode()
        name = self.service.host.agent.name
        self._queryable = (
            session.declare_queryable(host_key(site, robot, name), self._answer, complete=True)
            if queries
            else None
        )
        self._token = session.liveliness().declare_token(token_key(site, robot, name, incarnation))

    @property
    def failure(self) -> str:
        return self.service.failure

    @property
    def stop_answered(self) -> threading.Event:
        return self.service.stop_answered

    def _answer(self, query: zenoh.Query) -> None:
        payload = query.payload
        reply = self.service.answer(b"" if payload is None else payload.to_bytes())
        if reply is None:
            query.reply_err(f"host failed: {self.service.failure}")
            return
        query.reply(query.key_expr, reply, attachment=self._attachment)
        self.service.sent()

    def close(self) -> None:
        self._token.undeclare()
        if self._queryable is not None:
            self._queryable.undeclare()


class PendingCall:
    """One call under way: a query to every host on the agent's key, through `querier` (made
    by `host_querier`, declared once per host: cheaper per call than `Session.get`)."""

    def __init__(self, querier: zenoh.Querier, key: str, data: bytes, timeout_s: float) -> None:
        self._querier = querier
        self._data = data
        self._timeout_s = timeout_s
        self._deadline = time.monotonic() + timeout_s
        self._key = key
        self.resent = 0
        self._replies = self._send()

    def _send(self) -> zenoh.Handler[zenoh.Reply]:
        # zenoh's own channel, read with a blocking `recv`: a reply wakes this thread directly,
        # without a Python callback on zenoh's thread handing it over (a GIL switch and a
        # wake-up less per call). The query ends, closing the channel, when every host
        # reached has answered, when the link to a host closes (its process died), or at the
        # querier's timeout, which is the call's.
        return self._querier.get(payload=self._data)

    def wait(
        self,
        request: HostRequest,
        agent: str,
        *,
        accept: Callable[[str], str],
        gone: Callable[[], str],
        rejected: Callable[[str], None],
        tamper: Callable[[bytes], bytes] | None = None,
    ) -> tuple[HostReply, str]:
        """The first acceptable reply and the incarnation that sent it. `accept(incarnation)`
        says why a replier is not acceptable ("" if it is); `gone()` why the host cannot
        answer any more (its process died: "" while it may); other replies go to `rejected`.
        Raises HostFailedError. Ctrl-C interrupts the wait (zenoh's `recv` checks signals).

        A query that ends without any reply while the host is there (its token is known, its
        process runs) found no route to it yet: a declaration still under way, as just after a
        start. It is sent again, after RESEND_PAUSE_S, until the call's timeout (a query sent
        again has the querier's whole timeout: such a call may take up to twice as long)."""
        problems: list[str] = []
        replies = 0
        while True:
            try:
                item = self._replies.recv()
            except zenoh.ZError:  # the channel is closed: the query ended
                reason = gone()
                if replies == 0 and not reason and time.monotonic() < self._deadline:
                    time.sleep(RESEND_PAUSE_S)
                    self.resent += 1
                    self._replies = self._send()
                    continue
                what = (
                    f"no reply on {self._key} within {self._timeout_s:.1f} s"
                    if time.monotonic() >= self._deadline and not reason
                    else f"no acceptable reply on {self._key}"
                )
                raise HostFailedError(with_reasons(what, *problems, reason)) from None
            replies += 1
            problem = self._problem(item, request, agent, accept, tamper)
            if isinstance(problem, tuple):
                return problem
            problems.append(problem)
            rejected(f"call {request.call_id} to {agent}: {problem}")

    @staticmethod
    def _problem(
        item: zenoh.Reply,
        request: HostRequest,
        agent: str,
        accept: Callable[[str], str],
        tamper: Callable[[bytes], bytes] | None,
    ) -> tuple[HostReply, str] | str:
        if item.err is not None:
            return f"an error reply: {item.err.payload.to_bytes().decode(errors='replace')}"
        sample = item.ok
        assert sample is not None
        attachment = sample.attachment
        incarnation = "" if attachment is None else attachment.to_bytes().decode(errors="replace")
        refused = accept(incarnation)
        if refused:
            return refused
        return read_reply(sample.payload.to_bytes(), request, agent, incarnation, tamper)


def read_reply(
    data: bytes,
    request: HostRequest,
    agent: str,
    incarnation: str,
    tamper: Callable[[bytes], bytes] | None = None,
) -> tuple[HostReply, str] | str:
    """The reply `data` carries from `incarnation`, if it answers `request` to `agent`; else
    why not. (`tamper`: fault injection, applied to the bytes first.)"""
    if tamper is not None:
        data = tamper(data)
    try:
        reply = decode_reply(data)
    except MessageError as exc:
        return f"incarnation {incarnation!r} sent a reply that does not decode: {exc}"
    wrong = check_reply(reply, request, agent)
    if wrong:
        return f"incarnation {incarnation!r} sent {wrong}"
    return reply, incarnation


def with_reasons(what: str, *reasons: str) -> str:
    """`what`, and the reasons that say something, in parentheses."""
    said = [r for r in reasons if r]
    return f"{what} ({'; '.join(said)})" if said else what


class HostWatch:
    """The incarnations of every agent's host alive now, from their liveliness tokens."""

    def __init__(self, session: zenoh.Session, site: str, robot: str) -> None:
        self._prefix = f"{host_key(site, robot, '')}"
        self._alive: dict[str, set[str]] = {}
        self.seen: dict[str, list[str]] = {}  # every incarnation ever announced, in order
        self.seen_at: dict[tuple[str, str], float] = {}  # (agent, incarnation): monotonic time
        self.ignored: list[str] = []  # tokens under the prefix that name no incarnation
        self._changed = threading.Condition()
        self._subscriber = session.liveliness().declare_subscriber(
            self._prefix + "*/*", self._on_sample, history=True
        )

    def _on_sample(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        agent, _, incarnation = key.removeprefix(self._prefix).partition("/")
        with self._changed:
            if not agent or not incarnation:
                self.ignored.append(key)
                return
            alive = self._alive.setdefault(agent, set())
            if sample.kind == zenoh.SampleKind.PUT:
                alive.add(incarnation)
                self.seen.setdefault(agent, []).append(incarnation)
                self.seen_at.setdefault((agent, incarnation), time.monotonic())
            else:
                alive.discard(incarnation)
            self._changed.notify_all()

    def alive(self, agent: str) -> frozenset[str]:
        with self._changed:
            return frozenset(self._alive.get(agent, ()))

    def wait(
        self, ready: Callable[[], bool], *, timeout_s: float, abort: Callable[[], str]
    ) -> bool:
        """Until `ready()` (True), or `timeout_s` (False); `abort()` naming a reason raises
        HostFailedError. Waits in short slices, so that Ctrl-C is never held up."""
        deadline = time.monotonic() + timeout_s
        with self._changed:
            while not ready():
                reason = abort()
                if reason:
                    raise HostFailedError(reason)
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._changed.wait(min(POLL_S, remaining))
            return True

    def close(self) -> None:
        self._subscriber.undeclare()


def open_session(config: TransportConfig) -> zenoh.Session:
    return zenoh.open(config.to_zenoh())
