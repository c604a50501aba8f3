"""The lockstep calls to the agent processes the launcher started itself, over a Unix socket.

    <workdir>/calls.sock    the launcher listens; each process it starts connects once

Zenoh still announces every incarnation (its liveliness token), and carries the calls to agents
started elsewhere (`--external`), or to every agent with `--calls zenoh`. The launcher's own
processes are on its host, and there a query through zenoh's Python binding takes 0.3-0.45 ms
of round trip against 0.07 ms for a frame on a Unix socket (2 cores, loopback); a run makes
about 200 round trips one after the other (benchmarks/bench_distributed.py prints both runs).

Frames: a 4-byte little-endian length, then as many bytes. A process's first frame is its
hello, `<agent>\\n<incarnation>`; then every frame from the launcher is one encoded HostRequest
and every frame back its HostReply. The socket is in the work directory, which only this user
can enter (0700), as only this user can read the run's credentials there.
"""

from __future__ import annotations

import contextlib
import os
import select
import shutil
import socket
import struct
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

from activeobs.runtime.remote import HostReply, HostRequest, HostService
from activeobs.transport.hosting import HostFailedError, read_reply, with_reasons

SOCKET_NAME = "calls.sock"
MAX_PATH_BYTES = 100  # a Unix socket's path has room for 107 bytes on Linux
POLL_S = 0.05  # how often a wait for a reply looks at whether the host's process still runs
HELLO_TIMEOUT_S = 5.0  # from a connection to its hello
MAX_FRAME = 256 << 20  # bytes; a longer frame is taken for garbage

_HEADER = struct.Struct("<I")


class FrameError(Exception):
    """The bytes on a link are not frames."""


def send_frame(conn: socket.socket, data: bytes) -> None:
    conn.sendall(_HEADER.pack(len(data)) + data)


def read_frame(conn: socket.socket) -> bytes | None:
    """The next frame; None if the other end closed the link between frames."""
    header = _read_exactly(conn, _HEADER.size)
    if header is None:
        return None
    (size,) = _HEADER.unpack(header)
    if size > MAX_FRAME:
        raise FrameError(f"a frame of {size} bytes (at most {MAX_FRAME})")
    body = _read_exactly(conn, size) if size else b""
    if body is None:
        raise FrameError(f"the link closed inside a frame of {size} bytes")
    return body


def _read_exactly(conn: socket.socket, size: int) -> bytes | None:
    data = conn.recv(size, socket.MSG_WAITALL)
    if len(data) == size:
        return data
    if not data:
        return None
    # MSG_WAITALL may return early (a signal, a timeout): read on until it is whole.
    chunks = [data]
    got = len(data)
    while got < size:
        more = conn.recv(size - got)
        if not more:
            raise FrameError(f"the link closed after {got} of {size} bytes")
        chunks.append(more)
        got += len(more)
    return b"".join(chunks)


# --- the launcher's side ------------------------------------------------------------------------


class CallListener:
    """Listens on `path`; keeps each connected process's link by (agent, incarnation).
    `private_dir`: a folder made for the socket, removed with it."""

    @classmethod
    def in_folder(cls, folder: Path) -> CallListener:
        """A listener on `folder`/calls.sock, or, if that path is too long for a socket, in a
        new folder of this user's only (0700) in the system's temporary folder."""
        path = folder.resolve() / SOCKET_NAME
        if len(os.fsencode(path)) <= MAX_PATH_BYTES:
            return cls(path)
        private = Path(tempfile.mkdtemp(prefix="activeobs-calls-"))
        try:
            return cls(private / SOCKET_NAME, private_dir=private)
        except BaseException:
            shutil.rmtree(private, ignore_errors=True)
            raise

    def __init__(self, path: Path, *, private_dir: Path | None = None) -> None:
        self.path = path
        self._private_dir = private_dir
        path.unlink(missing_ok=True)
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._sock.bind(str(path))
        self._sock.listen(64)
        self._links: dict[tuple[str, str], socket.socket] = {}
        self._changed = threading.Condition()
        self.refused: list[str] = []  # connections that did not say hello properly, and why
        self._closed = False
        self._thread = threading.Thread(target=self._accept_all, name="call-socket", daemon=True)
        self._thread.start()

    def _accept_all(self) -> None:
        while True:
            try:
                conn, _ = self._sock.accept()
            except OSError:
                return  # closed
            try:
                conn.settimeout(HELLO_TIMEOUT_S)
                hello = read_frame(conn)
                conn.settimeout(None)
            except (OSError, FrameError) as exc:
                self._refuse(conn, f"no hello: {exc}")
                continue
            agent, newline, incarnation = (hello or b"").decode(errors="replace").partition("\n")
            if not (agent and newline and incarnation):
                self._refuse(conn, f"not a hello: {hello!r:.80}")
                continue
            with self._changed:
                if self._closed:
                    conn.close()
                    return
                taken = (agent, incarnation) in self._links
                if not taken:
                    self._links[(agent, incarnation)] = conn
                    self._changed.notify_all()
            if taken:  # an incarnation connects once: the first link stays
                self._refuse(conn, f"a second link for {agent} incarnation {incarnation}")

    def _refuse(self, conn: socket.socket, why: str) -> None:
        with self._changed:
            self.refused.append(why)
        conn.close()

    def link(self, agent: str, incarnation: str) -> socket.socket | None:
        with self._changed:
            return self._links.get((agent, incarnation))

    def wait(
        self, agent: str, incarnation: str, *, timeout_s: float, abort: Callable[[], str]
    ) -> bool:
        """Until the incarnation's link is there (True) or `timeout_s` (False); `abort()`
        naming a reason raises HostFailedError. Waits in short slices (Ctrl-C)."""
        deadline = time.monotonic() + timeout_s
        with self._changed:
            while (agent, incarnation) not in self._links:
                reason = abort()
                if reason:
                    raise HostFailedError(reason)
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._changed.wait(min(POLL_S, remaining))
            return True

    def drop(self, agent: str, incarnation: str) -> None:
        with self._changed:
            conn = self._links.pop((agent, incarnation), None)
        if conn is not None:
            conn.close()

    def close(self) -> None:
        with self._changed:
            self._closed = True
            links, self._links = list(self._links.values()), {}
        for conn in links:
            conn.close()
        with contextlib.suppress(OSError):
            self._sock.shutdown(socket.SHUT_RDWR)  # wakes the accepting thread
        self._sock.close()
        self._thread.join(timeout=1.0)
        self.path.unlink(missing_ok=True)
        if self._private_dir is not None:
            shutil.rmtree(self._private_dir, ignore_errors=True)


class SocketCall:
    """One call under way on an incarnation's link (None: it has none, the call fails).
    Same contract as `activeobs.transport.hosting.PendingCall.wait`."""

    resent = 0  # a frame on a live link always arrives: never sent again

    def __init__(
        self, conn: socket.socket | None, incarnation: str, data: bytes, timeout_s: float
    ) -> None:
        self._conn = conn
        self._incarnation = incarnation
        self._timeout_s = timeout_s
        self._deadline = time.monotonic() + timeout_s
        self._broken = "" if conn is not None else f"incarnation {incarnation} has no link"
        if conn is not None:
            try:
                send_frame(conn, data)
            except OSError as exc:
                self._broken = f"its link broke: {exc.strerror or exc}"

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
        conn = self._conn
        if self._broken or conn is None:
            raise HostFailedError(with_reasons(self._broken, gone()))
        incarnation = self._incarnation
        refused = accept(incarnation)
        if refused:
            raise HostFailedError(refused)
        try:
            data = self._read(conn, gone)
        except (OSError, FrameError) as exc:
            raise HostFailedError(with_reasons(f"its link broke: {exc}", gone())) from None
        if data is None:
            raise HostFailedError(with_reasons("its link closed", gone()))
        answer = read_reply(data, request, agent, incarnation, tamper)
        if isinstance(answer, str):  # the only replier sent what cannot be used
            rejected(f"call {request.call_id} to {agent}: {answer}")
            raise HostFailedError(answer)
        return answer

    def _read(self, conn: socket.socket, gone: Callable[[], str]) -> bytes | None:
        # Polled in slices: a process that died while a child of its own keeps the socket
        # open (no end of file) is still seen within POLL_S, by `gone`.
        poller = select.poll()
        poller.register(conn, select.POLLIN)
        while not poller.poll(POLL_S * 1000):
            reason = gone()
            if reason:
                raise HostFailedError(reason)
            if time.monotonic() >= self._deadline:
                raise HostFailedError(f"no reply within {self._timeout_s:.1f} s")
        conn.settimeout(max(self._deadline - time.monotonic(), POLL_S))
        try:
            return read_frame(conn)
        except TimeoutError:
            raise HostFailedError(f"no whole reply within {self._timeout_s:.1f} s") from None
        finally:
            conn.settimeout(None)


# --- the agent process's side -------------------------------------------------------------------


class LinkServer:
    """Connects an agent process to the launcher's socket and answers its calls, on a thread
    of its own, until the launcher closes the link or the host fails."""

    def __init__(self, path: str, service: HostService, *, incarnation: str) -> None:
        self._service = service
        self._conn = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._conn.connect(path)
        send_frame(self._conn, f"{service.host.agent.name}\n{incarnation}".encode())
        self.closed = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="call-link", daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        try:
            while True:
                data = read_frame(self._conn)
                if data is None:
                    return  # the launcher closed the link
                reply = self._service.answer(data)
                if reply is None:
                    return  # the host failed: the launcher sees the link close
                send_frame(self._conn, reply)
                self._service.sent()
        except (OSError, FrameError):
            return
        finally:
            self._conn.close()
            self.closed.set()

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self._conn.shutdown(socket.SHUT_RDWR)
        self._thread.join(timeout=1.0)
