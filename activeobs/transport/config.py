"""Transport configuration: endpoints, scouting, TLS and user/password authentication.

Secure by default: a node listens on 127.0.0.1 only (`allow_remote: true` to accept other hosts),
multicast scouting is off, and once `tls` is set every endpoint must be `tls/`. The model is
checked as a whole when it is built (a TransportConfigError lists every problem); the files it
names are checked, and a password looked up, when the zenoh settings are made.

    mode: peer                       # or client (connects to a zenoh router)
    listen: [tls/127.0.0.1:7447]     # default: tcp/127.0.0.1:0 (tls/... when tls is set)
    connect: [tls/127.0.0.1:7448]
    allow_remote: false              # true: listen beyond this host
    multicast_scouting: false
    gossip_scouting: true            # peers tell each other where they listen
    tls: {root_ca: ca.pem, certificate: node.pem, private_key: node.key, mutual: false}
    auth: {user: robot1, password: ..., credentials_file: users.txt}

Relative paths in a file are relative to that file. `load_transport_config` reads YAML
(`.yaml`, `.yml`) or JSON5 (`.json5`, `.json`; parsed by zenoh's own JSON5 reader).
"""

from __future__ import annotations

import ipaddress
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    ConfigDict,
    SecretStr,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from activeobs.core.errors import ScenarioError
from activeobs.scenario.problems import Loc, Problem, format_loc
from activeobs.scenario.schema_errors import translate_errors
from activeobs.scenario.yaml_io import YamlDocument, read_yaml
from activeobs.transport.errors import TransportConfigError

if TYPE_CHECKING:
    import zenoh

PROTOCOLS = ("tcp", "tls")
_YAML_SUFFIXES = (".yaml", ".yml")
_JSON5_SUFFIXES = (".json5", ".json")
_ENDPOINT = re.compile(
    r"^(?P<protocol>[a-z0-9]+)/(?P<host>\[[0-9A-Fa-f:.]+\]|[^/:\[\]#?]+):(?P<port>[0-9]{1,5})"
    r"(?P<options>[#?].*)?$"
)
_SOURCE = "transport config"


@dataclass(frozen=True)
class Endpoint:
    """A zenoh locator `protocol/host:port`, with zenoh's `#...` or `?...` options kept as is."""

    protocol: str
    host: str
    port: int
    text: str

    @property
    def is_loopback(self) -> bool:
        host = self.host.strip("[]")
        if host == "localhost":
            return True
        try:
            return ipaddress.ip_address(host).is_loopback
        except ValueError:  # a host name other than localhost: may resolve anywhere
            return False


def parse_endpoint(text: str) -> Endpoint:
    """`protocol/host:port[#options]`; ValueError saying what is wrong."""
    endpoint, reason = _parse_endpoint(text)
    if endpoint is None:
        raise ValueError(f"{text!r}: {reason}")
    return endpoint


def _parse_endpoint(text: str) -> tuple[Endpoint | None, str]:
    match = _ENDPOINT.fullmatch(text)
    if match is None:
        return None, "expected an endpoint such as 'tcp/127.0.0.1:7447'"
    protocol, port = match["protocol"], int(match["port"])
    if protocol not in PROTOCOLS:
        return None, f"protocol {protocol!r} is not supported (expected tcp or tls)"
    if port > 65535:
        return None, f"port {port} is out of range (0-65535)"
    return Endpoint(protocol, match["host"], port, text), ""


def _check_endpoint(text: str) -> str:
    endpoint, reason = _parse_endpoint(text)
    if endpoint is None:
        # A custom error, so that the message reads as ours, not "value error, ...".
        raise PydanticCustomError("endpoint", reason)
    return text


def _check_user(user: str) -> str:
    if not user or any(c == ":" or c.isspace() for c in user):
        raise PydanticCustomError("user", "expected a user name without ':' or white space")
    return user


EndpointText = Annotated[str, AfterValidator(_check_endpoint)]
# usrpwd lines are `user:password`: a user name cannot hold ':' or white space.
UserName = Annotated[str, AfterValidator(_check_user)]


def _resolve(path: Path | None, info: ValidationInfo) -> Path | None:
    """Relative paths are relative to the config file (context `base_dir`), if there is one."""
    if path is None or path.is_absolute():
        return path
    context = info.context
    base = context.get("base_dir") if isinstance(context, dict) else None
    return Path(base) / path if isinstance(base, Path) else path


class _Strict(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class TlsConfig(_Strict):
    """TLS on every link. Peers' certificates must be signed by `root_ca` (a CA certificate
    used directly as a node's certificate is refused)."""

    root_ca: Path  # PEM: the CA that signed the peers' certificates
    certificate: Path | None = None  # PEM: this node's certificate, needed to listen
    private_key: Path | None = None  # PEM: its key
    mutual: bool = False  # also present our certificate when connecting, and require theirs
    verify_name: bool = True  # the server's certificate must name the host we dialed

    @field_validator("root_ca", "certificate", "private_key", mode="after")
    @classmethod
    def _relative_to_file(cls, path: Path | None, info: ValidationInfo) -> Path | None:
        return _resolve(path, info)


class AuthConfig(_Strict):
    """User/password authentication (zenoh `usrpwd`), on every link.

    `credentials_file` holds `user:password` lines: the peers this node accepts (required to
    listen), and this node's own password when `password` is not given.
    """

    user: UserName
    password: SecretStr | None = None
    credentials_file: Path | None = None

    @field_validator("credentials_file", mode="after")
    @classmethod
    def _relative_to_file(cls, path: Path | None, info: ValidationInfo) -> Path | None:
        return _resolve(path, info)


class TransportConfig(_Strict):
    mode: Literal["peer", "client"] = "peer"
    listen: tuple[EndpointText, ...] | None = None  # None: one loopback port the OS chooses
    connect: tuple[EndpointText, ...] = ()
    allow_remote: bool = False
    multicast_scouting: bool = False
    gossip_scouting: bool = True
    tls: TlsConfig | None = None
    auth: AuthConfig | None = None

    @property
    def listen_endpoints(self) -> tuple[str, ...]:
        if self.listen is not None:
            return self.listen
        if self.mode == "client":
            return ()
        return (f"{'tls' if self.tls is not None else 'tcp'}/127.0.0.1:0",)

    @model_validator(mode="after")
    def _check_whole(self) -> TransportConfig:
        problems = self.problems()
        if problems:
            # Not a ValueError: pydantic would fold it into one location-less line.
            raise TransportConfigError(_SOURCE, [_line(p) for p in problems], problems)
        return self

    def problems(self) -> list[Problem]:
        """What is wrong with the combination of fields (each field is valid on its own)."""
        problems: list[Problem] = []
        listen = [("listen", i, parse_endpoint(e)) for i, e in enumerate(self.listen_endpoints)]
        connect = [("connect", i, parse_endpoint(e)) for i, e in enumerate(self.connect)]
        if self.mode == "client":
            if self.listen:
                problems.append(Problem(("listen",), "a client does not listen: remove it"))
            if not self.connect:
                problems.append(Problem(("connect",), "a client needs a router to connect to"))
        for field, index, endpoint in listen + connect:
            loc: Loc = (field, index)
            if field == "connect" and endpoint.port == 0:
                problems.append(Problem(loc, f"{endpoint.text!r}: cannot connect to port 0"))
            if field == "listen" and not endpoint.is_loopback and not self.allow_remote:
                problems.append(
                    Problem(
                        loc,
                        f"{endpoint.text!r} listens beyond this host ({endpoint.host} is not a "
                        "loopback address); set allow_remote: true to accept other hosts",
                    )
                )
            if endpoint.protocol == "tls" and self.tls is None:
                problems.append(
                    Problem(loc, f"{endpoint.text!r} is tls: the tls section is needed")
                )
            if endpoint.protocol == "tcp" and self.tls is not None:
                problems.append(
                    Problem(loc, f"{endpoint.text!r} is plain tcp but tls is set: use tls/...")
                )
        if self.tls is not None:
            problems += _tls_problems(self.tls, listens=bool(listen))
        if self.auth is not None:
            problems += _auth_problems(self.auth, listens=bool(listen))
        return problems

    def file_problems(self) -> list[Problem]:
        """Files named by the config that cannot be read."""
        named: list[tuple[Loc, Path | None]] = []
        if self.tls is not None:
            named.append((("tls", "root_ca"), self.tls.root_ca))
            named.append((("tls", "certificate"), self.tls.certificate))
            named.append((("tls", "private_key"), self.tls.private_key))
        if self.auth is not None:
            named.append((("auth", "credentials_file"), self.auth.credentials_file))
        return [
            Problem(loc, f"{path}: no such file")
            for loc, path in named
            if path is not None and not path.is_file()
        ]

    def zenoh_settings(self, *, redact: bool = False) -> tuple[tuple[str, str], ...]:
        """(zenoh config key, JSON5 value) pairs, for `zenoh.Config.insert_json5`.

        Raises TransportConfigError for a missing file or a password not found. `redact`
        replaces the password, for logs.
        """
        problems = self.file_problems()
        password = self._password(problems)
        if problems:
            raise TransportConfigError(_SOURCE, [_line(p) for p in problems], problems)
        settings: list[tuple[str, object]] = [
            ("mode", self.mode),
            ("listen/endpoints", list(self.listen_endpoints)),
            ("connect/endpoints", list(self.connect)),
            ("scouting/multicast/enabled", self.multicast_scouting),
            ("scouting/gossip/enabled", self.gossip_scouting),
        ]
        if self.tls is not None:
            tls = "transport/link/tls"
            settings.append((f"{tls}/root_ca_certificate", str(self.tls.root_ca)))
            if self.tls.certificate is not None and self.tls.private_key is not None:
                settings.append((f"{tls}/listen_certificate", str(self.tls.certificate)))
                settings.append((f"{tls}/listen_private_key", str(self.tls.private_key)))
                if self.tls.mutual:
                    settings.append((f"{tls}/connect_certificate", str(self.tls.certificate)))
                    settings.append((f"{tls}/connect_private_key", str(self.tls.private_key)))
            settings.append((f"{tls}/enable_mtls", self.tls.mutual))
            settings.append((f"{tls}/verify_name_on_connect", self.tls.verify_name))
        if self.auth is not None:
            usrpwd = "transport/auth/usrpwd"
            settings.append((f"{usrpwd}/user", self.auth.user))
            settings.append((f"{usrpwd}/password", "<redacted>" if redact else password))
            if self.auth.credentials_file is not None:
                settings.append((f"{usrpwd}/dictionary_file", str(self.auth.credentials_file)))
        return tuple((key, json.dumps(value)) for key, value in settings)

    def to_zenoh(self) -> zenoh.Config:
        """A zenoh.Config with these settings (needs the `zenoh` extra)."""
        import zenoh  # only here: the model itself works without zenoh

        config = zenoh.Config()
        for key, value in self.zenoh_settings():
            config.insert_json5(key, value)
        return config

    def _password(self, problems: list[Problem]) -> str:
        """This node's own password; appends a problem if it cannot be found."""
        if self.auth is None:
            return ""
        if self.auth.password is not None:
            return self.auth.password.get_secret_value()
        file = self.auth.credentials_file
        if file is None or not file.is_file():
            return ""  # already reported
        try:
            text = file.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            problems.append(Problem(("auth", "credentials_file"), f"{file}: cannot read: {exc}"))
            return ""
        for line in text.splitlines():
            user, sep, password = line.strip().partition(":")
            if sep and user == self.auth.user:
                return password
        problems.append(
            Problem(
                ("auth", "credentials_file"),
                f"{file}: no 'user:password' line for user {self.auth.user!r}, and no "
                "auth.password given",
            )
        )
        return ""


def _tls_problems(tls: TlsConfig, *, listens: bool) -> list[Problem]:
    problems: list[Problem] = []
    if (tls.certificate is None) != (tls.private_key is None):
        missing = "private_key" if tls.private_key is None else "certificate"
        problems.append(Problem(("tls", missing), "certificate and private_key go together"))
    elif tls.certificate is None and listens:
        problems.append(
            Problem(
                ("tls", "certificate"),
                "needed to listen on tls (with private_key); or set listen: [] to only connect",
            )
        )
    elif tls.certificate is None and tls.mutual:
        problems.append(Problem(("tls", "certificate"), "mutual TLS needs this node's certificate"))
    return problems


def _auth_problems(auth: AuthConfig, *, listens: bool) -> list[Problem]:
    problems: list[Problem] = []
    if auth.password is None and auth.credentials_file is None:
        problems.append(
            Problem(("auth",), "expected password, or a credentials_file with this user's line")
        )
    elif auth.credentials_file is None and listens:
        problems.append(
            Problem(
                ("auth", "credentials_file"),
                "needed to listen: the 'user:password' lines of the peers this node accepts",
            )
        )
    return problems


def _line(problem: Problem) -> str:
    return f"{format_loc(problem.loc)}: {problem.message}"


# --- files ------------------------------------------------------------------------------------


def load_transport_config(path: str | Path) -> TransportConfig:
    """Read a transport config file (YAML or JSON5). Raises TransportConfigError listing every
    problem as `file[:line]: field: what was expected`."""
    file = Path(path)
    source = str(file)
    suffix = file.suffix.lower()
    if suffix not in _YAML_SUFFIXES + _JSON5_SUFFIXES:
        known = ", ".join(_YAML_SUFFIXES + _JSON5_SUFFIXES)
        raise TransportConfigError(source, [f"{source}: unknown file type (expected {known})"])
    try:
        text = file.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise TransportConfigError(source, [f"{source}: not UTF-8 text ({exc.reason})"]) from None
    except OSError as exc:
        raise TransportConfigError(source, [f"{source}: cannot read: {exc.strerror}"]) from None
    if suffix in _YAML_SUFFIXES:
        try:
            document = read_yaml(text, source)
        except ScenarioError as exc:  # the strict YAML reader names file and line already
            raise TransportConfigError(source, exc.problems) from None
    else:
        document = YamlDocument(source, _read_json5(text, source), {})
    return _validate(document, file.resolve().parent)


def parse_transport_config(
    data: object, source: str = "<data>", base_dir: Path | None = None
) -> TransportConfig:
    """Validate already parsed data (a mapping), as from a file named `source`."""
    return _validate(YamlDocument(source, data, {}), base_dir)


def _validate(document: YamlDocument, base_dir: Path | None) -> TransportConfig:
    source = document.source
    data = {} if document.data is None else document.data
    if not isinstance(data, dict):
        raise TransportConfigError(source, [f"{source}: expected a mapping of transport settings"])
    context = {"base_dir": base_dir} if base_dir is not None else None
    try:
        config = TransportConfig.model_validate(data, context=context)
    except ValidationError as exc:
        problems = translate_errors(exc.errors(include_url=False), TransportConfig)
        raise TransportConfigError(source, _render(document, problems)) from None
    except TransportConfigError as exc:
        raise TransportConfigError(source, _render(document, exc.located)) from None
    files = config.file_problems()
    if files:
        raise TransportConfigError(source, _render(document, files))
    return config


def _render(document: YamlDocument, problems: Sequence[Problem]) -> list[str]:
    """One line per problem, in file order."""
    located = sorted(
        ((document.line_of(p.loc), i, p) for i, p in enumerate(problems)),
        key=lambda t: (t[0] or 0, t[1]),
    )
    lines = []
    for line, _, problem in located:
        where = f"{document.source}:{line}" if line is not None else document.source
        lines.append(f"{where}: {format_loc(problem.loc)}: {problem.message}")
    return lines


_JSON5_CARRIER = "{metadata: "  # zenoh keeps `metadata` as free-form JSON
_PEST_POSITION = re.compile(r"-->\s*(\d+):(\d+)")


def _read_json5(text: str, source: str) -> object:
    """JSON5 through zenoh's own reader (the one for its config files): no extra dependency."""
    if not text.strip():
        return None
    try:
        import zenoh
    except ImportError:
        raise TransportConfigError(
            source,
            [f"{source}: reading JSON5 needs zenoh (pip install 'activeobs[zenoh]'), or use YAML"],
        ) from None
    try:
        # On one line with the text, so that line numbers in errors stay right.
        carrier = zenoh.Config.from_json5(f"{_JSON5_CARRIER}{text}\n}}")
    except zenoh.ZError as exc:
        raise TransportConfigError(source, [_describe_json5_error(str(exc), source)]) from None
    return json.loads(carrier.get_json("metadata"))


def _describe_json5_error(message: str, source: str) -> str:
    position = _PEST_POSITION.search(message)
    detail = next(
        (ln.strip(" =") for ln in reversed(message.splitlines()) if ln.strip().startswith("=")),
        message.strip().splitlines()[-1] if message.strip() else "syntax error",
    )
    if position is None:
        return f"{source}: not valid JSON5: {detail}"
    line, column = int(position[1]), int(position[2])
    if line == 1:
        column = max(1, column - len(_JSON5_CARRIER))
    return f"{source}:{line}:{column}: not valid JSON5: {detail}"
