from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from activeobs.transport.config import (
    AuthConfig,
    TlsConfig,
    TransportConfig,
    load_transport_config,
    parse_endpoint,
)
from activeobs.transport.errors import TransportConfigError


def settings_of(config: TransportConfig) -> dict[str, object]:
    return {key: json.loads(value) for key, value in config.zenoh_settings()}


def write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def test_defaults_are_secure() -> None:
    values = settings_of(TransportConfig())
    assert values["mode"] == "peer"
    assert values["listen/endpoints"] == ["tcp/127.0.0.1:0"]
    assert values["connect/endpoints"] == []
    assert values["scouting/multicast/enabled"] is False
    assert not any(key.startswith("transport/") for key in values)


def test_tls_and_auth_settings(tmp_path: Path) -> None:
    users = write(tmp_path / "users.txt", "alice:secret\nbob:hunter2\n")
    for name in ("ca.pem", "node.pem", "node.key"):
        write(tmp_path / name, "-")
    config = TransportConfig(
        connect=("tls/127.0.0.1:7447",),
        tls=TlsConfig(
            root_ca=tmp_path / "ca.pem",
            certificate=tmp_path / "node.pem",
            private_key=tmp_path / "node.key",
            mutual=True,
        ),
        auth=AuthConfig(user="bob", credentials_file=users),
    )
    values = settings_of(config)
    assert values["listen/endpoints"] == ["tls/127.0.0.1:0"]  # the default follows tls
    assert values["transport/link/tls/root_ca_certificate"] == str(tmp_path / "ca.pem")
    assert values["transport/link/tls/listen_certificate"] == str(tmp_path / "node.pem")
    assert values["transport/link/tls/connect_private_key"] == str(tmp_path / "node.key")
    assert values["transport/link/tls/enable_mtls"] is True
    assert values["transport/auth/usrpwd/user"] == "bob"
    assert values["transport/auth/usrpwd/password"] == "hunter2"  # looked up in the file
    assert values["transport/auth/usrpwd/dictionary_file"] == str(users)
    redacted = dict(config.zenoh_settings(redact=True))
    assert "hunter2" not in json.dumps(redacted)
    assert "hunter2" not in repr(config)


@pytest.mark.parametrize(
    ("fields", "expected"),
    [
        ({"listen": ("tcp/0.0.0.0:7447",)}, r"listen\[0\]: .*allow_remote: true"),
        ({"listen": ("tcp/192.168.1.5:7447",)}, r"listen\[0\]: .*not a loopback address"),
        ({"listen": ("tcp/robot.local:7447",)}, r"listen\[0\]: .*beyond this host"),
        ({"connect": ("tcp/127.0.0.1:0",)}, r"connect\[0\]: .*port 0"),
        ({"connect": ("tls/127.0.0.1:7447",)}, r"connect\[0\]: .*tls section is needed"),
        ({"mode": "client"}, r"connect: a client needs a router"),
        (
            {"mode": "client", "listen": ("tcp/127.0.0.1:1",), "connect": ("tcp/127.0.0.1:2",)},
            r"listen: a client does not listen",
        ),
        (
            {"tls": TlsConfig(root_ca=Path("ca.pem"), certificate=Path("n.pem"))},
            r"tls.private_key: certificate and private_key go together",
        ),
        ({"tls": TlsConfig(root_ca=Path("ca.pem"))}, r"tls.certificate: needed to listen"),
        ({"auth": AuthConfig(user="a")}, r"auth: expected password"),
        (
            {"auth": AuthConfig(user="a", password="p")},
            r"auth.credentials_file: needed to listen",
        ),
    ],
)
def test_bad_combinations_name_the_field(fields: dict[str, object], expected: str) -> None:
    with pytest.raises(TransportConfigError, match=expected):
        TransportConfig.model_validate(fields)


def test_tls_refuses_plain_tcp_endpoints() -> None:
    tls = TlsConfig(root_ca=Path("ca.pem"))
    with pytest.raises(TransportConfigError, match=r"connect\[0\]: .*plain tcp but tls is set"):
        TransportConfig(listen=(), connect=("tcp/127.0.0.1:7447",), tls=tls)


def test_remote_listen_when_asked() -> None:
    config = TransportConfig(listen=("tcp/0.0.0.0:7447",), allow_remote=True)
    assert settings_of(config)["listen/endpoints"] == ["tcp/0.0.0.0:7447"]


@pytest.mark.parametrize(
    ("text", "loopback"),
    [
        ("tcp/127.0.0.1:7447", True),
        ("tcp/127.8.0.1:7447", True),
        ("tcp/localhost:7447", True),
        ("tcp/[::1]:7447", True),
        ("tls/[::]:7447", False),
        ("tcp/10.0.0.2:7447#iface=eth0", False),
    ],
)
def test_endpoints(text: str, loopback: bool) -> None:
    assert parse_endpoint(text).is_loopback is loopback


@pytest.mark.parametrize(
    "text", ["127.0.0.1:7447", "udp/127.0.0.1:7447", "tcp/127.0.0.1", "tcp/127.0.0.1:70000"]
)
def test_bad_endpoints(text: str) -> None:
    with pytest.raises(ValueError):
        parse_endpoint(text)


@settings(max_examples=50, deadline=None)
@given(st.ip_addresses(v=4), st.integers(0, 65535), st.sampled_from(["tcp", "tls"]))
def test_endpoint_parse_keeps_address(address: object, port: int, protocol: str) -> None:
    endpoint = parse_endpoint(f"{protocol}/{address}:{port}")
    assert (endpoint.protocol, endpoint.host, endpoint.port) == (protocol, str(address), port)
    assert endpoint.is_loopback == str(address).startswith("127.")


def test_missing_files_are_reported_when_settings_are_made(tmp_path: Path) -> None:
    config = TransportConfig(
        listen=(),
        connect=("tls/127.0.0.1:7447",),
        tls=TlsConfig(root_ca=tmp_path / "nope.pem"),
    )
    with pytest.raises(TransportConfigError, match=r"tls.root_ca: .*nope.pem: no such file"):
        config.zenoh_settings()


def test_password_not_in_credentials_file(tmp_path: Path) -> None:
    users = write(tmp_path / "users.txt", "alice:secret\n")
    config = TransportConfig(auth=AuthConfig(user="bob", credentials_file=users))
    with pytest.raises(TransportConfigError, match="no 'user:password' line for user 'bob'"):
        config.zenoh_settings()


# --- files ------------------------------------------------------------------------------------


def test_yaml_file_with_paths_relative_to_it(tmp_path: Path) -> None:
    folder = tmp_path / "conf"
    folder.mkdir()
    for name in ("ca.pem", "node.pem", "node.key", "users.txt"):
        write(folder / name, "alice:secret\n")
    file = write(
        folder / "transport.yaml",
        "listen: [tls/127.0.0.1:7447]\n"
        "connect: [tls/127.0.0.1:7448]\n"
        "tls: {root_ca: ca.pem, certificate: node.pem, private_key: node.key}\n"
        "auth:\n  user: alice\n  credentials_file: users.txt\n",
    )
    config = load_transport_config(file)
    assert config.tls is not None and config.tls.root_ca == folder.resolve() / "ca.pem"
    assert settings_of(config)["transport/auth/usrpwd/password"] == "secret"


def test_yaml_errors_give_file_line_and_field(tmp_path: Path) -> None:
    file = write(
        tmp_path / "t.yaml",
        "mode: peer\nlisten:\n  - tcp/0.0.0.0:7447\nmulticast_scoutin: true\n",
    )
    with pytest.raises(TransportConfigError) as caught:
        load_transport_config(file)
    problems = caught.value.problems
    assert any(
        p.startswith(f"{file}:4: multicast_scoutin: unknown key") and "multicast_scouting" in p
        for p in problems
    ), problems
    file = write(tmp_path / "u.yaml", "mode: peer\nlisten:\n  - tcp/0.0.0.0:7447\n")
    with pytest.raises(TransportConfigError, match=rf"{file}:3: listen\[0\]: .*allow_remote"):
        load_transport_config(file)


def test_wrong_type_names_what_was_expected(tmp_path: Path) -> None:
    file = write(tmp_path / "t.yaml", "mode: router\nmulticast_scouting: maybe\n")
    with pytest.raises(TransportConfigError) as caught:
        load_transport_config(file)
    text = "\n".join(caught.value.problems)
    assert f"{file}:1: mode: expected one of: peer, client" in text
    assert f"{file}:2: multicast_scouting: expected true or false" in text


def test_missing_file_named_in_the_config(tmp_path: Path) -> None:
    file = write(tmp_path / "t.yaml", "connect: [tls/127.0.0.1:7447]\nlisten: []\ntls: [a]\n")
    with pytest.raises(TransportConfigError, match=r":3: tls: expected a mapping with keys"):
        load_transport_config(file)
    write(file, "connect: [tls/127.0.0.1:7447]\nlisten: []\ntls:\n  root_ca: gone.pem\n")
    with pytest.raises(TransportConfigError, match=r":4: tls.root_ca: .*gone.pem: no such file"):
        load_transport_config(file)


def test_unreadable_or_unknown_files(tmp_path: Path) -> None:
    with pytest.raises(TransportConfigError, match="cannot read"):
        load_transport_config(tmp_path / "absent.yaml")
    with pytest.raises(TransportConfigError, match="unknown file type"):
        load_transport_config(write(tmp_path / "t.toml", ""))
    with pytest.raises(TransportConfigError, match="expected a mapping"):
        load_transport_config(write(tmp_path / "t.yaml", "- a\n"))
    with pytest.raises(TransportConfigError, match=r"t2.yaml:2:.*not valid YAML"):
        load_transport_config(write(tmp_path / "t2.yaml", "mode: peer\n  x: [\n"))


def test_empty_file_is_the_defaults(tmp_path: Path) -> None:
    assert load_transport_config(write(tmp_path / "t.yaml", "")) == TransportConfig()


def test_json5_file(tmp_path: Path) -> None:
    pytest.importorskip("zenoh")
    file = write(
        tmp_path / "t.json5",
        "// a zenoh-style file\n{\n  mode: 'peer',\n  connect: ['tcp/127.0.0.1:7447',],\n}\n",
    )
    assert load_transport_config(file) == TransportConfig(connect=("tcp/127.0.0.1:7447",))
    bad = write(tmp_path / "bad.json5", "{\n  mode: peer,\n}\n")
    with pytest.raises(TransportConfigError, match=rf"{bad}:2:\d+: not valid JSON5"):
        load_transport_config(bad)
    wrong = write(tmp_path / "wrong.json5", "{listen: ['tcp/0.0.0.0:1']}")
    with pytest.raises(TransportConfigError, match=r"wrong.json5: listen\[0\]: .*allow_remote"):
        load_transport_config(wrong)


def test_to_zenoh_inserts_json5_values() -> None:
    pytest.importorskip("zenoh")
    config = TransportConfig(connect=("tcp/127.0.0.1:7447",)).to_zenoh()
    assert json.loads(config.get_json("mode")) == "peer"
    assert json.loads(config.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False
