"""TLS and user/password authentication on loopback, with certificates made by the tests.

Zenoh does not fail `open` when a peer is refused: the session just has no peer. So every
refusal test checks the peer lists on both sides after a window, and that `wait_for_peers`
says clearly why.
"""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("zenoh")

from activeobs.runtime import topics
from activeobs.runtime.messages import Envelope, ScheduleRelease
from activeobs.transport.config import AuthConfig, TlsConfig, TransportConfig
from activeobs.transport.errors import PeerTimeoutError
from activeobs.transport.inbox import InboxQueue
from activeobs.transport.zenoh_transport import ZenohTransport
from tests.transport.conftest import (
    CONNECT_TIMEOUT_S,
    REFUSAL_WINDOW_S,
    Certs,
    cert_backends,
    free_port,
    make_certs,
    open_pair,
)


def assert_connected_and_talking(listener: ZenohTransport, dialer: ZenohTransport) -> None:
    dialer.wait_for_peers(timeout_s=CONNECT_TIMEOUT_S)
    listener.wait_for_peers(timeout_s=CONNECT_TIMEOUT_S)
    inbox = InboxQueue()
    listener.subscribe(topics.STEP_STATUS, inbox)
    dialer.wait_for_subscribers(topics.STEP_STATUS, timeout_s=CONNECT_TIMEOUT_S)
    envelope = Envelope(topics.STEP_STATUS, "task_exec.fetch", 1, 0.0, ScheduleRelease("r", 0.0))
    dialer.publish(topics.STEP_STATUS, envelope)
    assert inbox.get(timeout_s=CONNECT_TIMEOUT_S) == envelope


def assert_refused(listener: ZenohTransport, dialer: ZenohTransport, because: str) -> None:
    with pytest.raises(PeerTimeoutError, match=because) as caught:
        dialer.wait_for_peers(timeout_s=REFUSAL_WINDOW_S)
    assert "0 of 1 expected peer(s)" in str(caught.value)
    assert listener.peers() == ()
    assert dialer.peers() == ()


# --- TLS --------------------------------------------------------------------------------------


def tls_listener(
    port: int,
    certs: Certs,
    *,
    certificate: Path | None = None,
    private_key: Path | None = None,
    mutual: bool = False,
) -> TransportConfig:
    tls = TlsConfig(
        root_ca=certs.ca,
        certificate=certificate or certs.leaf,
        private_key=private_key or certs.leaf_key,
        mutual=mutual,
    )
    return TransportConfig(listen=(f"tls/127.0.0.1:{port}",), tls=tls)


def tls_dialer(port: int, tls: TlsConfig, host: str = "127.0.0.1") -> TransportConfig:
    return TransportConfig(listen=(), connect=(f"tls/{host}:{port}",), tls=tls)


@pytest.mark.parametrize("backend", cert_backends())
@pytest.mark.parametrize("host", ["127.0.0.1", "localhost"])
def test_tls_with_a_ca_and_a_leaf_certificate(tmp_path: Path, backend: str, host: str) -> None:
    certs = make_certs(tmp_path, backend)
    port = free_port()
    listener, dialer = open_pair(
        tls_listener(port, certs), tls_dialer(port, TlsConfig(root_ca=certs.ca), host)
    )
    with listener, dialer:
        assert_connected_and_talking(listener, dialer)
        assert [remote for _, remote in dialer.links()] == [f"tls/127.0.0.1:{port}"]


def test_tls_refuses_a_certificate_from_another_ca(certs: Certs) -> None:
    port = free_port()
    listener, dialer = open_pair(
        tls_listener(port, certs), tls_dialer(port, TlsConfig(root_ca=certs.other_ca))
    )
    with listener, dialer:
        assert_refused(listener, dialer, because="TLS is on")


def test_tls_refuses_a_ca_certificate_used_as_a_node_certificate(certs: Certs) -> None:
    port = free_port()
    listener, dialer = open_pair(
        tls_listener(port, certs, certificate=certs.ca, private_key=certs.ca_key),
        tls_dialer(port, TlsConfig(root_ca=certs.ca)),
    )
    with listener, dialer:
        assert_refused(listener, dialer, because="TLS is on")


def test_mutual_tls(certs: Certs) -> None:
    port = free_port()
    mutual = TlsConfig(
        root_ca=certs.ca, certificate=certs.leaf, private_key=certs.leaf_key, mutual=True
    )
    listener, dialer = open_pair(tls_listener(port, certs, mutual=True), tls_dialer(port, mutual))
    with listener, dialer:
        assert_connected_and_talking(listener, dialer)


def test_mutual_tls_refuses_a_peer_without_a_certificate(certs: Certs) -> None:
    port = free_port()
    listener, dialer = open_pair(
        tls_listener(port, certs, mutual=True), tls_dialer(port, TlsConfig(root_ca=certs.ca))
    )
    with listener, dialer:
        assert_refused(listener, dialer, because="TLS is on")


# --- user / password --------------------------------------------------------------------------


@pytest.fixture
def users(tmp_path: Path) -> Path:
    path = tmp_path / "users.txt"
    path.write_text("listener:l1st3n\nrobot:s3cret\n", encoding="utf-8")
    return path


def auth_listener(port: int, users: Path) -> TransportConfig:
    return TransportConfig(
        listen=(f"tcp/127.0.0.1:{port}",),
        auth=AuthConfig(user="listener", credentials_file=users),
    )


def auth_dialer(port: int, auth: AuthConfig | None) -> TransportConfig:
    return TransportConfig(listen=(), connect=(f"tcp/127.0.0.1:{port}",), auth=auth)


def test_auth_right_password_connects(users: Path) -> None:
    port = free_port()
    right = AuthConfig(user="robot", password="s3cret")
    listener, dialer = open_pair(auth_listener(port, users), auth_dialer(port, right))
    with listener, dialer:
        assert_connected_and_talking(listener, dialer)


def test_auth_wrong_password_is_refused(users: Path) -> None:
    port = free_port()
    wrong = AuthConfig(user="robot", password="guess")
    listener, dialer = open_pair(auth_listener(port, users), auth_dialer(port, wrong))
    with listener, dialer:
        assert_refused(listener, dialer, because="user/password auth is on .*'robot'")


def test_auth_peer_without_credentials_is_refused(users: Path) -> None:
    port = free_port()
    listener, dialer = open_pair(auth_listener(port, users), auth_dialer(port, None))
    with listener, dialer:
        with pytest.raises(PeerTimeoutError):
            dialer.wait_for_peers(timeout_s=REFUSAL_WINDOW_S)
        assert listener.peers() == ()
        # The listener, which has auth on, is the one to say why.
        with pytest.raises(PeerTimeoutError, match="user/password auth is on"):
            listener.wait_for_peers(timeout_s=0.01)
