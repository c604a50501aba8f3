"""Errors of the distributed transport, importable without zenoh installed."""

from __future__ import annotations

from collections.abc import Sequence

from activeobs.core.errors import ActiveObsError
from activeobs.scenario.problems import Problem


class TransportConfigError(ActiveObsError):
    """A transport configuration is invalid. `problems` holds one line per problem; `located`
    the same problems with their field paths, when known (to add file lines)."""

    def __init__(self, source: str, problems: list[str], located: Sequence[Problem] = ()) -> None:
        self.source = source
        self.problems = problems
        self.located = tuple(located)
        lines = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{source}: {len(problems)} problem(s)\n{lines}")


class TransportError(RuntimeError):
    """Something went wrong on the wire: no peer, no reply, a closed session."""


class PeerTimeoutError(TransportError):
    """Fewer peers than expected connected in time (or, with auth or TLS on, were refused)."""


class MatchTimeoutError(TransportError):
    """No remote subscriber or server for a key appeared in time."""


class NoReplyError(TransportError):
    """A request got no reply."""


class NoServerError(NoReplyError):
    """Nothing serves the requested topic."""


class RequestTimeoutError(NoReplyError):
    """A server was there but did not answer in time."""


class RemoteError(TransportError):
    """The server answered with an error: it rejected the request, or its handler raised."""


class TransportClosedError(TransportError):
    """The transport was used after `close()`."""


class HandlerError(TransportError):
    """A handler raised on one of zenoh's threads; `ZenohTransport.check()` raises it on yours."""

    def __init__(self, who: str, key: str, sender: str, cause: BaseException) -> None:
        self.who = who
        self.key = key
        self.sender = sender
        self.cause = cause
        super().__init__(f"{who} failed on {key} from {sender}: {type(cause).__name__}: {cause}")
