"""Agent messages over Zenoh: publish/subscribe, request/reply, liveliness, peers.

Every message is an `Envelope`, encoded with `activeobs.runtime.messages.encode` and sent
reliably with BLOCK congestion control (the default, DROP, loses messages under load). Incoming
bytes are decoded with `messages.decode`; a message that does not decode, has another schema
version, or names another topic than the key it came on is rejected: logged with its key and
sender (when the sender can be read), counted in `rejected`, and never passed on.

Threads: zenoh calls handlers on its own threads, possibly concurrently (one thread per link),
in arrival order per sender and key. A handler that raises is logged and counted, and the first
such error is raised again by `check()` on the caller's thread. A process whose agents are
single-threaded subscribes with an `InboxQueue` and drains it on its own thread. Do not call
`request` from inside a handler: it blocks a zenoh thread while waiting for zenoh.

A publisher's first messages are lost if it sends before zenoh has told it about a remote
subscriber; `wait_for_subscribers` (and `wait_for_server` for requests) waits until one matches.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from types import TracebackType

import msgspec

try:
    import zenoh
except ImportError as exc:  # the optional extra is not installed
    raise ImportError(
        "the Zenoh transport needs eclipse-zenoh: pip install 'activeobs[zenoh]'"
    ) from exc

from activeobs.runtime.bus import Handler
from activeobs.runtime.messages import Envelope, MessageError, decode, encode
from activeobs.transport.config import TransportConfig
from activeobs.transport.errors import (
    HandlerError,
    MatchTimeoutError,
    NoServerError,
    PeerTimeoutError,
    RemoteError,
    RequestTimeoutError,
    TransportClosedError,
    TransportError,
)
from activeobs.transport.keys import KeyExprError, KeySpace

log = logging.getLogger(__name__)

ReplyHandler = Callable[[Envelope], Envelope]
BytesHandler = Callable[[bytes], bytes]
LivelinessCallback = Callable[[str, bool], None]

# Marks error replies that come from an activeobs server, not from zenoh (such as "Timeout").
_ERROR_ENCODING = zenoh.Encoding.TEXT_PLAIN.with_schema("activeobs-error")
_POLL_S = 0.005
_UNKNOWN_SENDER = "an unknown sender"


class _Header(msgspec.Struct):
    """The envelope fields that name a sender; decodable when the rest is not."""

    sender: str = ""


_HEADER_DECODER = msgspec.msgpack.Decoder(_Header)


def _sender_of(data: bytes) -> str:
    try:
        sender = _HEADER_DECODER.decode(data).sender
    except msgspec.DecodeError:
        return _UNKNOWN_SENDER
    return repr(sender) if sender else _UNKNOWN_SENDER


class _RejectionError(Exception):
    def __init__(self, reason: str, sender: str) -> None:
        super().__init__(reason)
        self.reason = reason
        self.sender = sender


def _is_matching(status: object) -> bool:
    # zenoh 1.10's stubs say bool; at run time it is a MatchingStatus with `.matching`.
    matching = status if isinstance(status, bool) else getattr(status, "matching", None)
    if not isinstance(matching, bool):
        raise TypeError(f"unexpected zenoh matching status {status!r}")
    return matching


def _poll_until(done: Callable[[], bool], timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while not done():
        if time.monotonic() >= deadline:
            return False
        time.sleep(_POLL_S)
    return True


class Declaration:
    """A subscription, a server or a liveliness watch. `close()` ends it; so does closing the
    transport."""

    def __init__(
        self,
        what: str,
        entity: zenoh.Subscriber[None] | zenoh.Queryable[None],
        forget: Callable[[Declaration], None],
    ) -> None:
        self.what = what
        self._entity: zenoh.Subscriber[None] | zenoh.Queryable[None] | None = entity
        self._forget = forget

    def close(self) -> None:
        entity, self._entity = self._entity, None
        if entity is not None:
            entity.undeclare()
            self._forget(self)

    def __repr__(self) -> str:
        state = "closed" if self._entity is None else "open"
        return f"Declaration({self.what!r}, {state})"


class ZenohTransport:
    """One zenoh session for the agents of one robot at one site (see the module docstring)."""

    def __init__(self, config: TransportConfig, site: str, robot: str, *, name: str = "") -> None:
        self.keys = KeySpace(site, robot)
        self.config = config
        self.name = name or self.keys.prefix
        zenoh_config = config.to_zenoh()  # TransportConfigError for missing files
        try:
            self._session = zenoh.open(zenoh_config)
        except zenoh.ZError as exc:
            endpoints = ", ".join(config.listen_endpoints) or "none"
            raise TransportError(
                f"{self.name}: cannot open a zenoh session (listen: {endpoints}): {exc}"
            ) from None
        self._lock = threading.Lock()
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._declarations: list[Declaration] = []
        self._tokens: dict[str, zenoh.LivelinessToken] = {}
        self._rejected = 0
        self._handler_failures = 0
        self._first_failure: HandlerError | None = None
        self._closed = False

    # --- publish / subscribe ------------------------------------------------------------------

    def publish(self, topic: str, envelope: Envelope) -> None:
        """Send `envelope` to every subscriber of `topic`; blocks while the link is congested."""
        _check_addressed(topic, envelope)
        self._publisher(topic).put(encode(envelope))

    def subscribe(self, pattern: str, handler: Handler, *, subscriber: str = "") -> Declaration:
        """Call `handler` (on a zenoh thread) with every valid envelope on topics matching
        `pattern`: a topic, a prefix ending in '/**', or '**'. `subscriber` names it in logs."""
        key = self.keys.pattern_key(pattern)
        who = subscriber or f"subscriber of {pattern!r}"

        def on_sample(sample: zenoh.Sample) -> None:
            sample_key = str(sample.key_expr)
            data = sample.payload.to_bytes()
            try:
                if sample.kind != zenoh.SampleKind.PUT:
                    raise _RejectionError(f"a {sample.kind} sample, not a message", _UNKNOWN_SENDER)
                envelope = self._check(sample_key, data)
            except _RejectionError as rejected:
                self._reject(sample_key, rejected)
                return
            self._run(who, sample_key, repr(envelope.sender), lambda: handler(envelope))

        return self._declare(
            f"subscription {key}", lambda: self._session.declare_subscriber(key, on_sample)
        )

    def wait_for_subscribers(self, topic: str, *, timeout_s: float) -> None:
        """Return once a subscriber of `topic` in another session is known here, so that the
        next message is not lost; MatchTimeoutError after `timeout_s`. (Subscribers in this
        session always get every message.)"""
        key = self.keys.topic_key(topic)
        self._check_open()
        probe = self._session.declare_publisher(key, allowed_destination=zenoh.Locality.REMOTE)
        try:
            if not _poll_until(lambda: _is_matching(probe.matching_status), timeout_s):
                raise MatchTimeoutError(
                    f"{self.name}: no subscriber of {topic!r} ({key}) in another session "
                    f"within {timeout_s:.3f} s; peers: {len(self.peers())}"
                )
        finally:
            probe.undeclare()

    # --- request / reply ----------------------------------------------------------------------

    def serve(self, topic: str, handler: ReplyHandler, *, server: str = "") -> Declaration:
        """Answer requests on `topic`: `handler` (on a zenoh thread) gets the request envelope
        and returns the reply envelope. A rejected request or a raising handler is answered
        with an error, which the requester raises as RemoteError."""
        key = self.keys.topic_key(topic)

        def respond(data: bytes) -> tuple[str, bytes]:
            envelope = self._check(key, data)
            return envelope.sender, encode(handler(envelope))

        return self._serve(key, respond, server or f"server of {topic!r}")

    def serve_bytes(self, topic: str, handler: BytesHandler, *, server: str = "") -> Declaration:
        """As `serve`, for callers with their own encoding (such as the lockstep protocol)."""
        key = self.keys.topic_key(topic)

        def respond(data: bytes) -> tuple[str, bytes]:
            return _UNKNOWN_SENDER, handler(data)

        return self._serve(key, respond, server or f"server of {topic!r}")

    def request(self, topic: str, envelope: Envelope, *, timeout_s: float) -> Envelope:
        """Send a request and wait for its reply. Raises NoServerError, RequestTimeoutError
        (both NoReplyError) or RemoteError; a reply that does not decode is rejected and
        raised as RemoteError."""
        _check_addressed(topic, envelope)
        data = self.request_bytes(topic, encode(envelope), timeout_s=timeout_s)
        key = self.keys.topic_key(topic)
        try:
            return decode(data)
        except MessageError as exc:
            self._reject(key, _RejectionError(f"reply: {exc}", _sender_of(data)))
            raise RemoteError(f"{self.name}: the reply on {key} was rejected: {exc}") from None

    def request_bytes(self, topic: str, data: bytes, *, timeout_s: float) -> bytes:
        if timeout_s <= 0:
            raise ValueError(f"timeout_s must be > 0, got {timeout_s}")
        key = self.keys.topic_key(topic)
        self._check_open()
        replies = self._session.get(
            key,
            payload=data,
            timeout=timeout_s,
            target=zenoh.QueryTarget.BEST_MATCHING,
            consolidation=zenoh.ConsolidationMode.NONE,
            congestion_control=zenoh.CongestionControl.BLOCK,
        )
        try:
            reply = replies.recv()
        except zenoh.ZError:  # the query ended without any reply
            raise NoServerError(
                f"{self.name}: nothing serves {topic!r} ({key}); peers: {len(self.peers())}"
            ) from None
        sample = reply.ok
        if sample is not None:
            return sample.payload.to_bytes()
        error = reply.err
        text = "" if error is None else error.payload.to_string()
        if error is not None and error.encoding == _ERROR_ENCODING:
            raise RemoteError(f"{self.name}: request on {key}: {text}")
        raise RequestTimeoutError(
            f"{self.name}: no reply on {key} within {timeout_s:.3f} s (zenoh: {text})"
        )

    def wait_for_server(self, topic: str, *, timeout_s: float) -> None:
        """Return once a server of `topic` in another session is known here;
        MatchTimeoutError after `timeout_s`."""
        key = self.keys.topic_key(topic)
        self._check_open()
        probe = self._session.declare_querier(key, allowed_destination=zenoh.Locality.REMOTE)
        try:
            if not _poll_until(lambda: _is_matching(probe.matching_status), timeout_s):
                raise MatchTimeoutError(
                    f"{self.name}: no server of {topic!r} ({key}) in another session within "
                    f"{timeout_s:.3f} s; peers: {len(self.peers())}"
                )
        finally:
            probe.undeclare()

    # --- liveliness ---------------------------------------------------------------------------

    def announce(self, agent: str) -> None:
        """Declare `agent` alive until `retract(agent)` or until this session ends (also when
        the process dies: its peers notice the lost link)."""
        key = self.keys.liveliness_key(agent)
        with self._lock:
            self._check_open()
            if agent in self._tokens:
                raise ValueError(f"{self.name}: agent {agent!r} is announced already")
            self._tokens[agent] = self._session.liveliness().declare_token(key)

    def retract(self, agent: str) -> None:
        with self._lock:
            token = self._tokens.pop(agent, None)
        if token is None:
            raise ValueError(f"{self.name}: agent {agent!r} was not announced here")
        token.undeclare()

    def watch_liveliness(self, callback: LivelinessCallback) -> Declaration:
        """Call `callback(agent, alive)` (on a zenoh thread) for every agent of this robot
        already alive, then on every change."""
        pattern = self.keys.liveliness_pattern()

        def on_sample(sample: zenoh.Sample) -> None:
            key = str(sample.key_expr)
            try:
                agent = self.keys.agent_of(key)
            except KeyExprError as exc:
                self._reject(key, _RejectionError(f"liveliness token: {exc}", _UNKNOWN_SENDER))
                return
            alive = sample.kind == zenoh.SampleKind.PUT
            self._run("liveliness watcher", key, repr(agent), lambda: callback(agent, alive))

        return self._declare(
            f"liveliness watch {pattern}",
            lambda: self._session.liveliness().declare_subscriber(pattern, on_sample, history=True),
        )

    def alive_agents(self, *, timeout_s: float = 1.0) -> frozenset[str]:
        """The agents of this robot alive now, as far as the peers answer within `timeout_s`."""
        self._check_open()
        agents: set[str] = set()
        for reply in self._session.liveliness().get(
            self.keys.liveliness_pattern(), timeout=timeout_s
        ):
            if reply.ok is None:
                continue
            key = str(reply.ok.key_expr)
            try:
                agents.add(self.keys.agent_of(key))
            except KeyExprError as exc:
                self._reject(key, _RejectionError(f"liveliness token: {exc}", _UNKNOWN_SENDER))
        return frozenset(agents)

    # --- peers --------------------------------------------------------------------------------

    def peers(self) -> tuple[str, ...]:
        """Zenoh ids of the peers and routers this session is connected to, sorted."""
        self._check_open()
        info = self._session.info
        return tuple(sorted(str(z) for z in [*info.peers_zid(), *info.routers_zid()]))

    def links(self) -> tuple[tuple[str, str], ...]:
        """(local, remote) locators of every open link, sorted: `tls/...` when TLS is on."""
        self._check_open()
        return tuple(sorted((link.src, link.dst) for link in self._session.info.links()))

    def wait_for_peers(self, count: int = 1, *, timeout_s: float) -> tuple[str, ...]:
        """Wait until at least `count` peers are connected; PeerTimeoutError after `timeout_s`.

        With auth or TLS on, a refused peer does not fail `zenoh.open`: it just never appears,
        so this is where a wrong password or certificate shows."""
        if count < 1:
            raise ValueError(f"count must be >= 1, got {count}")
        if _poll_until(lambda: len(self.peers()) >= count, timeout_s):
            return self.peers()
        raise PeerTimeoutError(self._no_peer_message(count, timeout_s))

    def _no_peer_message(self, count: int, timeout_s: float) -> str:
        config = self.config
        connect = ", ".join(config.connect) or "none (waiting for peers to connect here)"
        lines = [
            f"{self.name}: {len(self.peers())} of {count} expected peer(s) connected within "
            f"{timeout_s:.3f} s; connect: {connect}; listen: "
            f"{', '.join(config.listen_endpoints) or 'none'}"
        ]
        if config.auth is not None:
            lines.append(
                f"user/password auth is on (user {config.auth.user!r}): a wrong or missing "
                "password on either side is refused exactly like this"
            )
        if config.tls is not None:
            lines.append(
                "TLS is on: a certificate not signed by tls.root_ca, or not naming the host "
                "dialed, is refused exactly like this"
            )
        return "; ".join(lines)

    # --- health -------------------------------------------------------------------------------

    @property
    def rejected(self) -> int:
        """Messages rejected so far (undecodable, other schema version, wrong topic)."""
        with self._lock:
            return self._rejected

    @property
    def handler_failures(self) -> int:
        with self._lock:
            return self._handler_failures

    def check(self) -> None:
        """Raise the first HandlerError seen on zenoh's threads, on the caller's thread."""
        with self._lock:
            failure = self._first_failure
        if failure is not None:
            raise failure

    # --- lifecycle ----------------------------------------------------------------------------

    def close(self) -> None:
        """End every declaration, token and publisher, and the session. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._publishers.clear()
            self._tokens.clear()
            declarations, self._declarations = self._declarations, []
        for declaration in declarations:
            declaration.close()
        self._session.close()

    @property
    def closed(self) -> bool:
        with self._lock:
            return self._closed

    def __enter__(self) -> ZenohTransport:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"ZenohTransport({self.name!r}, mode={self.config.mode!r}, closed={self.closed})"

    # --- internals ----------------------------------------------------------------------------

    def _check_open(self) -> None:
        if self._closed:
            raise TransportClosedError(f"{self.name}: the transport is closed")

    def _publisher(self, topic: str) -> zenoh.Publisher:
        key = self.keys.topic_key(topic)
        with self._lock:
            self._check_open()
            publisher = self._publishers.get(key)
            if publisher is None:
                publisher = self._session.declare_publisher(
                    key,
                    congestion_control=zenoh.CongestionControl.BLOCK,
                    reliability=zenoh.Reliability.RELIABLE,
                )
                self._publishers[key] = publisher
        return publisher

    def _declare(
        self,
        what: str,
        declare: Callable[[], zenoh.Subscriber[None] | zenoh.Queryable[None]],
    ) -> Declaration:
        with self._lock:
            self._check_open()
            declaration = Declaration(what, declare(), self._forget)
            self._declarations.append(declaration)
        return declaration

    def _forget(self, declaration: Declaration) -> None:
        with self._lock:
            if declaration in self._declarations:
                self._declarations.remove(declaration)

    def _serve(
        self, key: str, respond: Callable[[bytes], tuple[str, bytes]], who: str
    ) -> Declaration:
        def on_query(query: zenoh.Query) -> None:
            with query:
                payload = query.payload
                data = b"" if payload is None else payload.to_bytes()
                try:
                    sender, reply = respond(data)
                except _RejectionError as rejected:
                    self._reject(key, rejected)
                    self._reply_error(query, key, f"rejected: {rejected.reason}")
                    return
                except Exception as exc:
                    failure = self._record_failure(who, key, _sender_of(data), exc)
                    self._reply_error(query, key, str(failure))
                    return
                try:
                    query.reply(key, reply)
                except zenoh.ZError as exc:
                    log.error("%s: could not reply on %s to %s: %s", self.name, key, sender, exc)

        return self._declare(
            f"server {key}", lambda: self._session.declare_queryable(key, on_query, complete=True)
        )

    def _reply_error(self, query: zenoh.Query, key: str, text: str) -> None:
        try:
            query.reply_err(text, encoding=_ERROR_ENCODING)
        except zenoh.ZError as exc:
            log.error("%s: could not send an error reply on %s: %s", self.name, key, exc)

    def _check(self, key: str, data: bytes) -> Envelope:
        """The envelope in `data`, which arrived on `key`; _RejectionError if unacceptable."""
        try:
            topic = self.keys.topic_of(key)
            envelope = decode(data)
        except (KeyExprError, MessageError) as exc:
            raise _RejectionError(str(exc), _sender_of(data)) from None
        if envelope.topic != topic:
            raise _RejectionError(
                f"it is addressed to topic {envelope.topic!r}, not {topic!r}", repr(envelope.sender)
            )
        return envelope

    def _reject(self, key: str, rejected: _RejectionError) -> None:
        with self._lock:
            self._rejected += 1
        log.error(
            "%s: rejected a message on %s from %s: %s",
            self.name,
            key,
            rejected.sender,
            rejected.reason,
        )

    def _run(self, who: str, key: str, sender: str, call: Callable[[], None]) -> None:
        try:
            call()
        except Exception as exc:
            self._record_failure(who, key, sender, exc)

    def _record_failure(self, who: str, key: str, sender: str, exc: Exception) -> HandlerError:
        failure = HandlerError(who, key, sender, exc)
        failure.__cause__ = exc
        log.error("%s: %s", self.name, failure, exc_info=exc)
        with self._lock:
            self._handler_failures += 1
            if self._first_failure is None:
                self._first_failure = failure
        return failure


def _check_addressed(topic: str, envelope: Envelope) -> None:
    if envelope.topic != topic:
        raise ValueError(
            f"envelope from {envelope.sender!r} is addressed to {envelope.topic!r}, "
            f"not to {topic!r}"
        )
