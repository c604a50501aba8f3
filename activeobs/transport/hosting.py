"""Agent hosts over Zenoh: the lockstep calls of `activeobs.runtime.remote` as queries.

An agent's process declares a queryable on `activeobs/<site>/<robot>/host/<agent>` and answers
each call with the agent's reply; the runtime's process sends each call as a query and waits for
the one reply. Calls are sequential, so a host never runs two at once.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

import zenoh

from activeobs.runtime.messages import MessageError
from activeobs.runtime.remote import AgentHost, HostReply, encode_reply
from activeobs.transport.config import TransportConfig

_LOG = logging.getLogger(__name__)

HOST = "host"
ALIVE = "alive"


def host_key(site: str, robot: str, agent: str) -> str:
    return f"activeobs/{site}/{robot}/{HOST}/{agent}"


def alive_key(site: str, robot: str, agent: str) -> str:
    return f"activeobs/{site}/{robot}/{ALIVE}/{agent}"


class HostUnavailableError(RuntimeError):
    """No reply from an agent's host within the timeout: the process is gone or cut off."""


class ZenohHostServer:
    """Serves one AgentHost on its key, and announces the agent's liveliness."""

    def __init__(
        self,
        session: zenoh.Session,
        site: str,
        robot: str,
        host: AgentHost,
        *,
        on_stop: Callable[[], None] | None = None,
    ) -> None:
        self._host = host
        self._lock = threading.Lock()
        self._on_stop = on_stop
        name = host.agent.name
        self._queryable = session.declare_queryable(host_key(site, robot, name), self._answer)
        self._token = session.liveliness().declare_token(alive_key(site, robot, name))

    def _answer(self, query: zenoh.Query) -> None:
        payload = query.payload
        data = b"" if payload is None else payload.to_bytes()
        try:
            with self._lock:
                reply = self._host.handle_bytes(data)
        except MessageError as exc:
            # Malformed or from another version: say so to the caller, keep serving.
            _LOG.error("rejected a call on %s: %s", query.key_expr, exc)
            reply = encode_reply(
                HostReply(-1, self._host.agent.name, error=f"rejected by the host: {exc}")
            )
        query.reply(query.key_expr, reply)

    def close(self) -> None:
        self._token.undeclare()
        self._queryable.undeclare()


class ZenohHostChannel:
    """The runtime's side: one query per call, the reply's bytes back."""

    def __init__(
        self, session: zenoh.Session, site: str, robot: str, agent: str, *, timeout_s: float
    ) -> None:
        self._session = session
        self._key = host_key(site, robot, agent)
        self._timeout_s = timeout_s
        self.agent = agent

    def call(self, data: bytes) -> bytes:
        return self.begin(data)()

    def begin(self, data: bytes) -> Callable[[], bytes]:
        """Send the query now; the returned function waits for its reply."""
        replies = self._session.get(self._key, payload=data, timeout=self._timeout_s)
        return lambda: self._first(replies)

    def _first(self, replies: zenoh.Handler[zenoh.Reply]) -> bytes:
        for reply in replies:
            if reply.ok is not None:
                return bytes(reply.ok.payload.to_bytes())
            raise HostUnavailableError(f"agent {self.agent!r} answered with an error: {reply.err}")
        raise HostUnavailableError(
            f"agent {self.agent!r} did not answer on {self._key} within {self._timeout_s:.1f} s"
        )


def alive_agents(session: zenoh.Session, site: str, robot: str, timeout_s: float) -> set[str]:
    """The agents whose liveliness tokens are visible now."""
    prefix = f"activeobs/{site}/{robot}/{ALIVE}/"
    names: set[str] = set()
    for reply in session.liveliness().get(prefix + "*", timeout=timeout_s):
        if reply.ok is not None:
            names.add(str(reply.ok.key_expr).removeprefix(prefix))
    return names


def open_session(config: TransportConfig) -> zenoh.Session:
    return zenoh.open(config.to_zenoh())


class LivelinessWatch:
    """Calls `on_gone(agent)` when an agent's liveliness token disappears."""

    def __init__(
        self, session: zenoh.Session, site: str, robot: str, on_gone: Callable[[str], None]
    ) -> None:
        prefix = f"activeobs/{site}/{robot}/{ALIVE}/"

        def changed(sample: zenoh.Sample) -> None:
            if sample.kind == zenoh.SampleKind.DELETE:
                on_gone(str(sample.key_expr).removeprefix(prefix))

        self._subscriber = session.liveliness().declare_subscriber(prefix + "*", changed)

    def close(self) -> None:
        self._subscriber.undeclare()
