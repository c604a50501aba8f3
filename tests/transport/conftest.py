"""Loopback helpers for the transport tests: free ports, bounded waits, test certificates.

Tests that need zenoh call `pytest.importorskip("zenoh")` themselves, so that the key and
config tests still run where the extra is not installed.
"""

from __future__ import annotations

import datetime
import ipaddress
import shutil
import socket
import subprocess
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from activeobs.transport.config import TransportConfig

if TYPE_CHECKING:
    from activeobs.transport.zenoh_transport import ZenohTransport

SITE = "lib"
ROBOT = "r1"
CONNECT_TIMEOUT_S = 5.0  # generous: a healthy loopback connection takes milliseconds
REFUSAL_WINDOW_S = 1.0  # a refused login shows within milliseconds; wait this long to be sure


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port: int = probe.getsockname()[1]
    return port


def wait_until(done: Callable[[], bool], timeout_s: float = CONNECT_TIMEOUT_S) -> bool:
    deadline = time.monotonic() + timeout_s
    while not done():
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.005)
    return True


@dataclass(frozen=True)
class Pair:
    listener: ZenohTransport
    dialer: ZenohTransport
    port: int


def open_pair(
    listen: TransportConfig, connect: TransportConfig, *, site: str = SITE, robot: str = ROBOT
) -> tuple[ZenohTransport, ZenohTransport]:
    from activeobs.transport.zenoh_transport import ZenohTransport

    listener = ZenohTransport(listen, site, robot, name="listener")
    try:
        dialer = ZenohTransport(connect, site, robot, name="dialer")
    except BaseException:
        listener.close()
        raise
    return listener, dialer


@pytest.fixture
def pair() -> Iterator[Pair]:
    """Two connected sessions on loopback, plain TCP."""
    port = free_port()
    listener, dialer = open_pair(
        TransportConfig(listen=(f"tcp/127.0.0.1:{port}",)),
        TransportConfig(connect=(f"tcp/127.0.0.1:{port}",)),
    )
    try:
        dialer.wait_for_peers(timeout_s=CONNECT_TIMEOUT_S)
        listener.wait_for_peers(timeout_s=CONNECT_TIMEOUT_S)
        yield Pair(listener, dialer, port)
    finally:
        dialer.close()
        listener.close()


# --- test certificates ------------------------------------------------------------------------


@dataclass(frozen=True)
class Certs:
    """A CA, a leaf certificate it signed for 127.0.0.1 and localhost, and an unrelated CA."""

    ca: Path
    ca_key: Path
    leaf: Path
    leaf_key: Path
    other_ca: Path


def cert_backends() -> list[str]:
    backends = []
    try:
        import cryptography  # noqa: F401

        backends.append("cryptography")
    except ImportError:
        pass
    if shutil.which("openssl") is not None:
        backends.append("openssl")
    return backends


def make_certs(directory: Path, backend: str) -> Certs:
    directory.mkdir(parents=True, exist_ok=True)
    if backend == "cryptography":
        _cryptography_certs(directory)
    elif backend == "openssl":
        _openssl_certs(directory)
    else:
        raise ValueError(f"unknown certificate backend {backend!r}")
    return Certs(
        directory / "ca.pem",
        directory / "ca.key",
        directory / "leaf.pem",
        directory / "leaf.key",
        directory / "other_ca.pem",
    )


@pytest.fixture(scope="session")
def certs(tmp_path_factory: pytest.TempPathFactory) -> Certs:
    backends = cert_backends()
    if not backends:
        pytest.skip("neither the cryptography package nor the openssl command is available")
    return make_certs(tmp_path_factory.mktemp("certs"), backends[0])


def _cryptography_certs(directory: Path) -> None:
    from cryptography import x509
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    start = datetime.datetime.now(datetime.UTC) - datetime.timedelta(days=1)
    end = start + datetime.timedelta(days=30)

    def name(text: str) -> x509.Name:
        return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, text)])

    def save_key(key: ec.EllipticCurvePrivateKey, path: Path) -> None:
        path.write_bytes(
            key.private_bytes(
                serialization.Encoding.PEM,
                serialization.PrivateFormat.PKCS8,
                serialization.NoEncryption(),
            )
        )

    def save_cert(cert: x509.Certificate, path: Path) -> None:
        path.write_bytes(cert.public_bytes(serialization.Encoding.PEM))

    def make_ca(common_name: str) -> tuple[ec.EllipticCurvePrivateKey, x509.Certificate]:
        key = ec.generate_private_key(ec.SECP256R1())
        cert = (
            x509.CertificateBuilder()
            .subject_name(name(common_name))
            .issuer_name(name(common_name))
            .public_key(key.public_key())
            .serial_number(x509.random_serial_number())
            .not_valid_before(start)
            .not_valid_after(end)
            .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
            .sign(key, hashes.SHA256())
        )
        return key, cert

    ca_key, ca_cert = make_ca("activeobs test CA")
    leaf_key = ec.generate_private_key(ec.SECP256R1())
    leaf = (
        x509.CertificateBuilder()
        .subject_name(name("activeobs test node"))
        .issuer_name(ca_cert.subject)
        .public_key(leaf_key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(start)
        .not_valid_after(end)
        .add_extension(
            x509.SubjectAlternativeName(
                [x509.DNSName("localhost"), x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]
            ),
            critical=False,
        )
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .sign(ca_key, hashes.SHA256())
    )
    _, other_ca = make_ca("unrelated CA")
    save_key(ca_key, directory / "ca.key")
    save_cert(ca_cert, directory / "ca.pem")
    save_key(leaf_key, directory / "leaf.key")
    save_cert(leaf, directory / "leaf.pem")
    save_cert(other_ca, directory / "other_ca.pem")


def _openssl_certs(directory: Path) -> None:
    def run(*args: str) -> None:
        subprocess.run(["openssl", *args], cwd=directory, check=True, capture_output=True)

    ec_key = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
    for stem, subject in (("ca", "activeobs test CA"), ("other_ca", "unrelated CA")):
        run(
            "req", "-x509", *ec_key, "-keyout", f"{stem}.key", "-out", f"{stem}.pem",
            "-days", "30", "-subj", f"/CN={subject}",
            "-addext", "basicConstraints=critical,CA:TRUE",
        )  # fmt: skip
    run("req", *ec_key, "-keyout", "leaf.key", "-out", "leaf.csr", "-subj", "/CN=node")
    (directory / "leaf.ext").write_text(
        "subjectAltName=DNS:localhost,IP:127.0.0.1\nbasicConstraints=critical,CA:FALSE\n"
    )
    run(
        "x509", "-req", "-in", "leaf.csr", "-CA", "ca.pem", "-CAkey", "ca.key",
        "-CAcreateserial", "-days", "30", "-extfile", "leaf.ext", "-out", "leaf.pem",
    )  # fmt: skip
