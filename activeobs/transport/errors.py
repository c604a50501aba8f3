"""Errors of the distributed transport, importable without zenoh installed."""

from __future__ import annotations

from activeobs.core.errors import ActiveObsError


class TransportConfigError(ActiveObsError):
    """A transport configuration is invalid. `problems` holds one line per problem."""

    def __init__(self, source: str, problems: list[str]) -> None:
        self.source = source
        self.problems = problems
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
