"""Distributed transport for activeobs agents: Zenoh (the optional `zenoh` extra).

Keys, configuration, errors and the inbox work without zenoh installed; `ZenohTransport` and
`Declaration` import zenoh when first used:

    from activeobs.transport import TransportConfig, ZenohTransport

    with ZenohTransport(TransportConfig(connect=("tcp/127.0.0.1:7447",)), "lib", "r1") as bus:
        bus.wait_for_peers(timeout_s=5.0)
        ...

See docs/distributed.md.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from activeobs.transport.config import (
    AuthConfig,
    Endpoint,
    TlsConfig,
    TransportConfig,
    load_transport_config,
    parse_endpoint,
    parse_transport_config,
)
from activeobs.transport.errors import (
    HandlerError,
    MatchTimeoutError,
    NoReplyError,
    NoServerError,
    PeerTimeoutError,
    RemoteError,
    RequestTimeoutError,
    TransportClosedError,
    TransportConfigError,
    TransportError,
)
from activeobs.transport.inbox import InboxQueue
from activeobs.transport.keys import KeyExprError, KeySpace

if TYPE_CHECKING:
    from activeobs.transport.zenoh_transport import Declaration, ZenohTransport

_NEEDS_ZENOH = frozenset({"Declaration", "ZenohTransport"})


def __getattr__(name: str) -> object:
    if name in _NEEDS_ZENOH:
        from activeobs.transport import zenoh_transport

        return getattr(zenoh_transport, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "AuthConfig",
    "Declaration",
    "Endpoint",
    "HandlerError",
    "InboxQueue",
    "KeyExprError",
    "KeySpace",
    "MatchTimeoutError",
    "NoReplyError",
    "NoServerError",
    "PeerTimeoutError",
    "RemoteError",
    "RequestTimeoutError",
    "TlsConfig",
    "TransportClosedError",
    "TransportConfig",
    "TransportConfigError",
    "TransportError",
    "ZenohTransport",
    "load_transport_config",
    "parse_endpoint",
    "parse_transport_config",
]
