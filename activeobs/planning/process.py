"""Run one planner component as a child process with a hard deadline.

The child gets its own session (so a terminal's Ctrl-C reaches only us, and we decide), and on
every way out of `run_until` -- normal exit, deadline, or an exception in this process such as
KeyboardInterrupt -- it is dead and reaped before we return (`ChildProcess`: before its `with`
block is left, for callers that watch several children at once). The planner components run here
(the Fast Downward translator and search binary, pyperplan) do not fork children of their own,
which is why they are run directly instead of through a driver script: a killed driver would
orphan its children, and orphans are reaped by PID 1, which in a container often never does.

`WarmModuleRunner` runs a Python module's `__main__` like `python -m module`, without paying for
the interpreter start and the imports on every call (about 60 ms, most of a small replan): a
long-lived server process imports the module once and forks one child per call. Each child
starts from the server's state, which never runs the module itself, so a call sees the same
fresh state as `python -m` would and gives the same output; it is killed and reaped (by the
server, its parent) at the deadline, so the guarantee above holds for each call. Only the idle
server outlives a call; `close()` ends it.
"""

from __future__ import annotations

import contextlib
import json
import os
import select
import signal
import subprocess
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any


@dataclass(frozen=True)
class ProcessOutcome:
    """`returncode` is None when the process was killed at the deadline. `pid` is the child's
    (already reaped) process id, for logs."""

    pid: int
    returncode: int | None
    stdout: str
    stderr: str
    elapsed_s: float

    @property
    def timed_out(self) -> bool:
        return self.returncode is None


def _kill_session(proc: subprocess.Popen[bytes]) -> None:
    """SIGKILL the child's process group; it may already be gone, which is fine."""
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)


def run_until(
    cmd: Sequence[str | Path],
    *,
    deadline_s: float,
    cwd: Path,
    stdin_path: Path | None = None,
    env: Mapping[str, str] | None = None,
) -> ProcessOutcome:
    """Run `cmd` until it exits or `time.monotonic()` reaches `deadline_s`, whichever is first."""
    start_s = time.monotonic()
    with contextlib.ExitStack() as stack:
        stdin: IO[bytes] | int = (
            stack.enter_context(stdin_path.open("rb"))
            if stdin_path is not None
            else subprocess.DEVNULL
        )
        proc = subprocess.Popen(
            [str(part) for part in cmd],
            cwd=cwd,
            stdin=stdin,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=None if env is None else dict(env),
            start_new_session=True,
        )
    returncode: int | None
    try:
        try:
            out, err = proc.communicate(timeout=max(0.0, deadline_s - time.monotonic()))
            returncode = proc.returncode
        except subprocess.TimeoutExpired:
            _kill_session(proc)
            out, err = proc.communicate()  # reaps the child and drains its pipes
            returncode = None
    except BaseException:
        # Interrupted while waiting (KeyboardInterrupt, ...): never leave the child running.
        _kill_session(proc)
        proc.wait()
        raise
    return ProcessOutcome(
        pid=proc.pid,
        returncode=returncode,
        stdout=out.decode(errors="replace"),
        stderr=err.decode(errors="replace"),
        elapsed_s=time.monotonic() - start_s,
    )


class ChildProcess:
    """A child in its own session whose output goes to files, for callers that watch several
    at once. It is killed and reaped by `close()` (and on leaving a `with` block) if it is still
    running: use it in a `with` block so that no way out leaves it behind."""

    def __init__(
        self,
        cmd: Sequence[str | Path],
        *,
        cwd: Path,
        stdout_path: Path,
        stderr_path: Path,
        stdin_path: Path | None = None,
    ) -> None:
        self._start_s = time.monotonic()
        self._stdout_path, self._stderr_path = stdout_path, stderr_path
        self._killed = False
        with contextlib.ExitStack() as stack:
            stdin: IO[bytes] | int = (
                stack.enter_context(stdin_path.open("rb"))
                if stdin_path is not None
                else subprocess.DEVNULL
            )
            out = stack.enter_context(stdout_path.open("wb"))
            err = stack.enter_context(stderr_path.open("wb"))
            self._proc = subprocess.Popen(
                [str(part) for part in cmd],
                cwd=cwd,
                stdin=stdin,
                stdout=out,
                stderr=err,
                start_new_session=True,
            )
        # Popen.wait(timeout) polls with sleeps of up to 50 ms; a pidfd wakes us at the exit.
        self._pidfd: int | None = None
        with contextlib.suppress(AttributeError, OSError):
            self._pidfd = os.pidfd_open(self._proc.pid)

    @property
    def pid(self) -> int:
        return self._proc.pid

    def done(self) -> bool:
        """True once the child has exited (it is reaped then)."""
        return self._proc.poll() is not None

    def wait(self, until_s: float) -> bool:
        """Wait until the child exits or `time.monotonic()` reaches `until_s`; True if it
        exited."""
        if self._proc.poll() is not None:
            return True
        if self._pidfd is not None:
            select.select([self._pidfd], [], [], max(0.0, until_s - time.monotonic()))
            return self._proc.poll() is not None
        try:
            self._proc.wait(timeout=max(0.0, until_s - time.monotonic()))
        except subprocess.TimeoutExpired:
            return False
        return True

    def close(self) -> None:
        """Kill the child if it still runs, and reap it."""
        if self._proc.poll() is None:
            self._killed = True
            _kill_session(self._proc)
        self._proc.wait()
        if self._pidfd is not None:
            os.close(self._pidfd)
            self._pidfd = None

    def outcome(self) -> ProcessOutcome:
        """What it did; call after `close()` (returncode None: it was killed)."""
        returncode = None if self._killed else self._proc.returncode
        return ProcessOutcome(
            pid=self._proc.pid,
            returncode=returncode,
            stdout=_read_text(self._stdout_path),
            stderr=_read_text(self._stderr_path),
            elapsed_s=time.monotonic() - self._start_s,
        )

    def __enter__(self) -> ChildProcess:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --------------------------------------------------------------------------------------------
# A warm server that forks one child per call

# The server's source, run with `python -c` so that it imports nothing but the stdlib and the
# preloaded modules. Protocol, one JSON line each way per call: the request {"argv", "cwd",
# "stdout", "stderr", "timeout_s"}, the reply {"pid", "returncode", "elapsed_s"} with returncode
# null when the child was killed: at its timeout, or because the client wrote a "cancel" line
# while it ran (a "cancel" between calls is ignored). The child's output goes to the files named
# in the request. EOF on stdin ends the server, killing a running child first.
_SERVER_SOURCE = r"""
import json, os, runpy, select, signal, sys, time, traceback

MODULE = sys.argv[1]
for name in sys.argv[2:]:
    __import__(name)
pending = b""


def read_line(timeout_s):
    # A line from stdin without its newline, b"" at EOF, None at the timeout.
    global pending
    while b"\n" not in pending:
        if timeout_s is not None and not select.select([0], [], [], timeout_s)[0]:
            return None
        chunk = os.read(0, 65536)
        if not chunk:
            return b""
        pending += chunk
        timeout_s = None if timeout_s is None else 0.0
    line, pending = pending.split(b"\n", 1)
    return line


def child(request):
    code = 1
    try:
        os.chdir(request["cwd"])
        for fd, path in ((1, request["stdout"]), (2, request["stderr"])):
            os.dup2(os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644), fd)
        os.dup2(os.open(os.devnull, os.O_RDONLY), 0)
        sys.argv = [MODULE, *request["argv"]]
        try:
            runpy.run_module(MODULE, run_name="__main__", alter_sys=True)
            code = 0
        except SystemExit as exc:
            if exc.code is None or isinstance(exc.code, int):
                code = exc.code or 0
            else:
                print(exc.code, file=sys.stderr)
        except BaseException:
            traceback.print_exc()
        sys.stdout.flush()
        sys.stderr.flush()
    finally:
        os._exit(code)


def wait(pid, timeout_s):
    # (exit code or None if killed, whether stdin reached EOF)
    deadline = time.monotonic() + timeout_s
    try:
        watch = [os.pidfd_open(pid)]
    except (AttributeError, OSError):
        watch = []
    eof = False
    try:
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                return os.waitstatus_to_exitcode(status), eof
            left = deadline - time.monotonic()
            if left <= 0:
                break
            ready = select.select([0, *watch], [], [], left if watch else min(left, 0.002))[0]
            if 0 in ready:
                line = read_line(0.0)
                if line == b"":
                    eof = True
                    break
                if line == b"cancel":
                    break
    finally:
        for fd in watch:
            os.close(fd)
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    os.waitpid(pid, 0)
    return None, eof


signal.signal(signal.SIGINT, signal.SIG_IGN)
while True:
    line = read_line(None)
    if line == b"":
        break
    if not line.startswith(b"{"):
        continue
    request = json.loads(line)
    start = time.monotonic()
    pid = os.fork()
    if pid == 0:
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        child(request)
    returncode, eof = wait(pid, request["timeout_s"])
    reply = {"pid": pid, "returncode": returncode, "elapsed_s": time.monotonic() - start}
    os.write(1, (json.dumps(reply) + "\n").encode())
    if eof:
        break
"""

# How long the server may take to answer past the deadline it was given before it counts as
# hung: it only has to kill and reap one child.
_SERVER_GRACE_S = 1.0


class WarmModuleRunner:
    """`python -m module argv...` without the start-up cost: see the module docstring.

    `preload` are the modules the server imports once (the module itself by default). `env` is
    the server's environment (PYTHONHASHSEED, PYTHONPATH...), fixed for its lifetime. The server
    starts on the first call and again after it was killed. One call at a time: `run` waits
    for another thread's call to end, `try_run` does not.
    """

    def __init__(
        self,
        module: str,
        *,
        python: str | Path,
        env: Mapping[str, str],
        preload: Sequence[str] = (),
    ) -> None:
        self.module = module
        self._cmd = [str(python), "-c", _SERVER_SOURCE, module, *(preload or (module,))]
        self._env = dict(env)
        self._server: subprocess.Popen[bytes] | None = None
        self._owner_pid = os.getpid()
        self._lock = threading.Lock()

    @property
    def server_pid(self) -> int | None:
        """The idle server's pid, or None when it is not running (or is another process's)."""
        server = self._server
        if server is None or self._owner_pid != os.getpid() or server.poll() is not None:
            return None
        return server.pid

    def run(self, argv: Sequence[str | Path], *, deadline_s: float, cwd: Path) -> ProcessOutcome:
        """Like `run_until([python, "-m", module, *argv], ...)`, without stdin. The child's
        output is in `cwd`/<module>.stdout and .stderr as well."""
        with self._lock:
            return self._run(argv, deadline_s=deadline_s, cwd=cwd)

    def try_run(
        self, argv: Sequence[str | Path], *, deadline_s: float, cwd: Path
    ) -> ProcessOutcome | None:
        """`run`, or None at once if another thread's call is using the server."""
        if not self._lock.acquire(blocking=False):
            return None
        try:
            return self._run(argv, deadline_s=deadline_s, cwd=cwd)
        finally:
            self._lock.release()

    def start(self) -> None:
        """Start the server now if it is not running, so that the first call need not wait
        for its interpreter and imports (it imports while this process goes on)."""
        with self._lock:
            self._start()

    def close(self) -> None:
        """End the server (it exits on EOF) and reap it. Safe to call more than once."""
        with self._lock:
            self._stop(kill=False)

    def __enter__(self) -> WarmModuleRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _forget_if_forked(self) -> None:
        """In a forked copy of the owner, the server and its pipes are the owner's: leave them."""
        if self._owner_pid != os.getpid():
            self._server = None
            self._owner_pid = os.getpid()

    def _start(self) -> subprocess.Popen[bytes]:
        self._forget_if_forked()
        if self._server is not None and self._server.poll() is None:
            return self._server
        self._stop(kill=True)
        self._server = subprocess.Popen(
            self._cmd,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=self._env,
            start_new_session=True,
        )
        return self._server

    def _stop(self, *, kill: bool) -> None:
        self._forget_if_forked()
        server, self._server = self._server, None
        if server is None:
            return
        if not kill and server.stdin is not None:
            with contextlib.suppress(OSError):
                server.stdin.close()
            try:
                server.wait(timeout=_SERVER_GRACE_S)
            except subprocess.TimeoutExpired:
                kill = True
        if kill:
            _kill_session(server)
            server.wait()
        for pipe in (server.stdin, server.stdout):
            if pipe is not None:
                with contextlib.suppress(OSError):
                    pipe.close()

    def _run(self, argv: Sequence[str | Path], *, deadline_s: float, cwd: Path) -> ProcessOutcome:
        start_s = time.monotonic()
        out_path, err_path = cwd / f"{self.module}.stdout", cwd / f"{self.module}.stderr"
        server = self._start()
        assert server.stdin is not None and server.stdout is not None
        request = {
            "argv": [str(a) for a in argv],
            "cwd": str(cwd),
            "stdout": str(out_path),
            "stderr": str(err_path),
            "timeout_s": max(0.0, deadline_s - time.monotonic()),
        }
        try:
            server.stdin.write((json.dumps(request) + "\n").encode())
            server.stdin.flush()
            reply = _read_line(server.stdout, deadline_s + _SERVER_GRACE_S)
        except BaseException:
            # Interrupted (KeyboardInterrupt...) or the server is gone: ask it to kill its child.
            self._cancel(server)
            raise
        if reply is None:  # hung or dead: kill it and its child; the next call starts another
            self._stop(kill=True)
            return ProcessOutcome(
                pid=server.pid,
                returncode=None,
                stdout="",
                stderr="the module server stopped answering",
                elapsed_s=time.monotonic() - start_s,
            )
        answer: dict[str, Any] = json.loads(reply)
        return ProcessOutcome(
            pid=int(answer["pid"]),
            returncode=answer["returncode"],
            stdout=_read_text(out_path),
            stderr=_read_text(err_path),
            elapsed_s=time.monotonic() - start_s,
        )

    def _cancel(self, server: subprocess.Popen[bytes]) -> None:
        """Have the server kill and reap its child; kill the server if it does not answer."""
        assert server.stdin is not None and server.stdout is not None
        try:
            server.stdin.write(b"cancel\n")
            server.stdin.flush()
            answered = _read_line(server.stdout, time.monotonic() + _SERVER_GRACE_S) is not None
        except BaseException:
            answered = False
        if not answered:
            self._stop(kill=True)


def _read_line(pipe: IO[bytes], deadline_s: float) -> bytes | None:
    """One line from `pipe` by `deadline_s`, or None (timeout, or the writer is gone)."""
    fd = pipe.fileno()
    data = b""
    while not data.endswith(b"\n"):
        left_s = deadline_s - time.monotonic()
        if left_s <= 0.0:
            return None
        ready, _, _ = select.select([fd], [], [], left_s)
        if not ready:
            return None
        chunk = os.read(fd, 4096)
        if not chunk:
            return None
        data += chunk
    return data


def _read_text(path: Path) -> str:
    try:
        return path.read_bytes().decode(errors="replace")
    except OSError:
        return ""
