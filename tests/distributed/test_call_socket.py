"""The launcher's call socket: frames, links by incarnation, and every way a call can fail."""

from __future__ import annotations

import re
import socket
import struct
import threading
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("zenoh")

from activeobs.distributed.call_socket import (
    MAX_FRAME,
    CallListener,
    FrameError,
    LinkServer,
    SocketCall,
    read_frame,
    send_frame,
)
from activeobs.runtime.agent import Agent
from activeobs.runtime.remote import (
    AgentHost,
    HostReply,
    HostRequest,
    HostService,
    decode_reply,
    encode_reply,
    encode_request,
)
from activeobs.transport.hosting import HostFailedError

TIMEOUT_S = 10.0


@pytest.fixture
def listener(tmp_path: Path) -> Iterator[CallListener]:
    calls = CallListener.in_folder(tmp_path)
    yield calls
    calls.close()


def _ok(_: str) -> str:
    return ""


def _alive() -> str:
    return ""


def _call(
    listener: CallListener,
    incarnation: str,
    request: HostRequest,
    *,
    agent: str = "probe",
    gone: Callable[[], str] = _alive,
    rejected: list[str] | None = None,
) -> HostReply:
    pending = SocketCall(
        listener.link(agent, incarnation), incarnation, encode_request(request), TIMEOUT_S
    )
    sink = rejected if rejected is not None else []
    reply, sender = pending.wait(request, agent, accept=_ok, gone=gone, rejected=sink.append)
    assert sender == incarnation
    return reply


class _RawHost:
    """A process that says hello and then answers each call with `answer(request bytes)`
    (None: it closes the link instead)."""

    def __init__(self, path: Path, incarnation: str, answer: Callable[[bytes], bytes | None]):
        self.conn = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.conn.connect(str(path))
        send_frame(self.conn, f"probe\n{incarnation}".encode())
        self._answer = answer
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        with self.conn:
            while (data := read_frame(self.conn)) is not None:
                reply = self._answer(data)
                if reply is None:
                    return
                send_frame(self.conn, reply)


def test_a_host_answers_its_calls_in_order_over_the_socket(listener: CallListener) -> None:
    service = HostService(AgentHost(Agent("probe")))
    server = LinkServer(str(listener.path), service, incarnation="1-a")
    try:
        assert listener.wait("probe", "1-a", timeout_s=TIMEOUT_S, abort=_alive)
        assert listener.link("probe", "2-b") is None  # links are by incarnation
        first = _call(listener, "1-a", HostRequest(1, "start", 0.0))
        second = _call(listener, "1-a", HostRequest(2, "tick", 1.0))
        assert (first.call_id, first.agent, first.error) == (1, "probe", "")
        assert (second.call_id, second.error) == (2, "")
        assert service.host.calls_handled == 2
        stop = _call(listener, "1-a", HostRequest(3, "stop", 2.0))
        assert stop.error == "" and service.stop_answered.wait(TIMEOUT_S)
    finally:
        server.close()
    assert server.closed.is_set()


def test_a_host_that_closes_its_link_fails_the_call(listener: CallListener) -> None:
    _RawHost(listener.path, "1-a", lambda data: None)
    assert listener.wait("probe", "1-a", timeout_s=TIMEOUT_S, abort=_alive)
    with pytest.raises(HostFailedError, match=re.escape("its link closed (its process exited)")):
        _call(listener, "1-a", HostRequest(1, "start", 0.0), gone=lambda: "its process exited")


def test_a_host_that_dies_without_closing_its_link_is_seen_by_gone(
    listener: CallListener,
) -> None:
    """A child of the host's process may keep the socket open: no end of file comes."""
    hold = threading.Event()

    def never(data: bytes) -> None:
        hold.wait()

    _RawHost(listener.path, "1-a", never)
    assert listener.wait("probe", "1-a", timeout_s=TIMEOUT_S, abort=_alive)
    looks = iter(["", "", "killed by SIGKILL"])
    try:
        with pytest.raises(HostFailedError, match="killed by SIGKILL"):
            _call(listener, "1-a", HostRequest(1, "start", 0.0), gone=lambda: next(looks))
    finally:
        hold.set()


@pytest.mark.parametrize(
    ("answer", "problem"),
    [
        (lambda data: b"\x93garbage", "does not decode"),
        (lambda data: encode_reply(HostReply(7, "probe")), r"the reply to call 7, not to call 1"),
        (lambda data: encode_reply(HostReply(1, "someone")), r"a reply from 'someone'"),
    ],
)
def test_a_reply_that_cannot_answer_the_call_is_rejected_and_fails_it(
    listener: CallListener, answer: Callable[[bytes], bytes], problem: str
) -> None:
    _RawHost(listener.path, "1-a", answer)
    assert listener.wait("probe", "1-a", timeout_s=TIMEOUT_S, abort=_alive)
    rejected: list[str] = []
    with pytest.raises(HostFailedError, match=problem):
        _call(listener, "1-a", HostRequest(1, "start", 0.0), rejected=rejected)
    assert len(rejected) == 1 and problem in rejected[0] and "call 1 to probe" in rejected[0]


def test_a_call_to_an_incarnation_without_a_link_fails_at_once(listener: CallListener) -> None:
    with pytest.raises(HostFailedError, match=re.escape("incarnation 3-c has no link (gone)")):
        _call(listener, "3-c", HostRequest(1, "start", 0.0), gone=lambda: "gone")


def test_a_connection_without_a_hello_or_for_a_linked_incarnation_is_refused(
    listener: CallListener,
) -> None:
    first = LinkServer(
        str(listener.path), HostService(AgentHost(Agent("probe"))), incarnation="1-a"
    )
    assert listener.wait("probe", "1-a", timeout_s=TIMEOUT_S, abort=_alive)
    for hello in (b"no newline here", b"probe\n1-a"):
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as conn:
            conn.connect(str(listener.path))
            send_frame(conn, hello)
            conn.settimeout(TIMEOUT_S)
            assert conn.recv(1) == b""  # closed by the listener
    assert len(listener.refused) == 2
    assert "not a hello" in listener.refused[0]
    assert "a second link for probe incarnation 1-a" in listener.refused[1]
    # The first link is still the incarnation's.
    assert _call(listener, "1-a", HostRequest(1, "start", 0.0)).error == ""
    first.close()


def test_waiting_for_a_link_stops_when_the_process_is_gone(listener: CallListener) -> None:
    with pytest.raises(HostFailedError, match="exited with code 2"):
        listener.wait("probe", "1-a", timeout_s=TIMEOUT_S, abort=lambda: "exited with code 2")
    assert not listener.wait("probe", "1-a", timeout_s=0.1, abort=_alive)


def test_a_folder_too_deep_for_a_socket_path_gets_a_private_one(tmp_path: Path) -> None:
    deep = tmp_path / ("d" * 60) / ("e" * 60)
    deep.mkdir(parents=True)
    calls = CallListener.in_folder(deep)
    try:
        assert calls.path.parent != deep.resolve()
        assert calls.path.parent.stat().st_mode & 0o777 == 0o700
        service = HostService(AgentHost(Agent("probe")))
        server = LinkServer(str(calls.path), service, incarnation="x")
        assert calls.wait("probe", "x", timeout_s=TIMEOUT_S, abort=_alive)
        server.close()
    finally:
        calls.close()
    assert not calls.path.parent.exists()
    short = CallListener.in_folder(tmp_path)
    try:
        assert short.path == tmp_path.resolve() / "calls.sock"
    finally:
        short.close()
    assert not short.path.exists()


@settings(max_examples=50, deadline=None)
@given(st.lists(st.binary(max_size=70_000), max_size=5))
def test_frames_arrive_whole_and_in_order(payloads: list[bytes]) -> None:
    left, right = socket.socketpair()
    with left, right:
        writer = threading.Thread(target=lambda: [send_frame(left, p) for p in payloads])
        writer.start()
        got = [read_frame(right) for _ in payloads]
        writer.join()
        left.shutdown(socket.SHUT_WR)
        assert got == payloads
        assert read_frame(right) is None  # closed between frames


def test_a_frame_too_long_or_cut_short_is_an_error() -> None:
    left, right = socket.socketpair()
    with left, right:
        left.sendall(struct.pack("<I", MAX_FRAME + 1))
        with pytest.raises(FrameError, match="a frame of"):
            read_frame(right)
    left, right = socket.socketpair()
    with left, right:
        left.sendall(struct.pack("<I", 10) + b"abc")
        left.shutdown(socket.SHUT_WR)
        with pytest.raises(FrameError, match="closed after 3 of 10 bytes"):
            read_frame(right)


class _FailingJournal:
    def append(self, call_id: int, request: bytes, reply: bytes) -> None:
        raise OSError("disk full")


def test_a_host_service_fails_for_good_on_a_journal_error_but_answers_garbage() -> None:
    service = HostService(AgentHost(Agent("probe"), _FailingJournal()))
    refused = service.answer(b"\x00not a request")
    assert refused is not None
    assert "rejected by the host" in decode_reply(refused).error
    assert service.failure == ""
    assert service.answer(encode_request(HostRequest(1, "start", 0.0))) is None
    assert service.failure == "OSError: disk full"
    assert service.answer(encode_request(HostRequest(1, "start", 0.0))) is None  # for good
