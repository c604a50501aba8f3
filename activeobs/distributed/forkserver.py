"""A fork server for agent processes: one fresh interpreter imports what every agent process
needs, once, then forks a child for each agent process the launcher starts.

    python -m activeobs.distributed.forkserver [DOMAIN ...]   (the launcher starts it; JSON lines)

Each DOMAIN (a domain name or folder, as a scenario gives it) is parsed once here too, before
the first fork: every agent reads its domain, and its children find it parsed already.

Requests on stdin, one per line: `{"argv": [...], "log": PATH}`: fork a child that runs
`agent_process.main(argv)` in a session of its own, its output appended to PATH. Answers on
stdout: `{"ready": true}` once the imports are done, `{"started": PID}` for each request in
order, and `{"exited": PID, "code": CODE}` when a child ends (CODE < 0: killed by signal
-CODE). At the end of its input (the launcher closed it, or is gone) the server exits, and its
children, which watch their parent, follow.

A child inherits the imports but no thread (the server starts none), so it can open its own
zenoh session. (multiprocessing's fork server would also run the caller's `__main__` module
again in every child.)
"""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading
import traceback
from importlib import import_module
from types import FrameType
from typing import IO, NoReturn

# Imported once here rather than in each agent process: what every one imports, and the map
# (shapely, numpy, scipy), which five of the nine import. Every agent reads its domain, whose
# PDDL unified_planning parses: its reader and engines are imported here too (the engines with
# ConfigSpace deferred by `import_engines`: it alone took about 1.1 s of CPU per process). A
# child still imports what only its agent needs (the planner), and builds nothing but its agent.
PRELOAD = (
    "activeobs.distributed.agent_process",
    "activeobs.experiments.run",
    "activeobs.transport.hosting",
    "activeobs.agents.map_services",
    "unified_planning.io",
)


def _send(fd: int, message: dict[str, object]) -> None:
    # One write per line, well under PIPE_BUF: atomic, even from the SIGCHLD handler.
    os.write(fd, json.dumps(message).encode() + b"\n")


def _child(argv: list[str], log_path: str, protocol: int) -> NoReturn:
    code = 1
    try:
        os.close(protocol)  # the server's: the launcher must see it close with the server
        os.setsid()
        for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGCHLD):
            signal.signal(signum, signal.SIG_DFL)
        log = os.open(log_path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        nothing = os.open(os.devnull, os.O_RDONLY)
        for target, source in ((0, nothing), (1, log), (2, log)):
            os.dup2(source, target)
        os.close(log)
        os.close(nothing)
        from activeobs.distributed.agent_process import main

        code = main(argv)
    except BaseException:
        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)  # none of the server's exit handlers


def main(domains: list[str]) -> int:
    # The protocol gets stdout's pipe to itself; anything else printed goes to stderr.
    out = os.dup(1)
    os.dup2(2, 1)
    for module in PRELOAD:
        import_module(module)
    from activeobs.planning.up_setup import import_engines

    import_engines()
    if domains:
        from activeobs.domains.registry import load_definition

        for domain in domains:
            load_definition(domain)  # cached: about 0.25 s of CPU less in each agent process
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the launcher's to handle

    def reap(signum: int, frame: FrameType | None) -> None:
        while True:
            try:
                pid, status = os.waitpid(-1, os.WNOHANG)
            except ChildProcessError:
                return
            if pid == 0:
                return
            _send(out, {"exited": pid, "code": os.waitstatus_to_exitcode(status)})

    signal.signal(signal.SIGCHLD, reap)
    _send(out, {"ready": True})
    for line in sys.stdin.buffer:
        request = json.loads(line)
        pid = os.fork()
        if pid == 0:
            _child(list(request["argv"]), str(request["log"]), out)
        _send(out, {"started": pid})
    return 0


class ForkServerError(RuntimeError):
    """The fork server could not start a process (it is gone, or never got ready)."""


class ForkServer:
    """The launcher's side: starts the server, asks it for processes, hears their ends."""

    def __init__(self, *, ready_timeout_s: float = 60.0, domains: tuple[str, ...] = ()) -> None:
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "activeobs.distributed.forkserver", *domains],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            start_new_session=True,  # signals from a terminal are the launcher's
        )
        self._started: queue.SimpleQueue[int | None] = queue.SimpleQueue()
        self._exits: dict[int, int] = {}
        self._changed = threading.Condition()
        self._ready = threading.Event()
        assert self._proc.stdout is not None
        self._reader = threading.Thread(
            target=self._read, args=(self._proc.stdout,), name="forkserver", daemon=True
        )
        self._reader.start()
        self._ready_timeout_s = ready_timeout_s
        self._lock = threading.Lock()

    def _read(self, stream: IO[bytes]) -> None:
        for line in stream:
            message = json.loads(line)
            if "ready" in message:
                self._ready.set()
            elif "started" in message:
                self._started.put(int(message["started"]))
            elif "exited" in message:
                with self._changed:
                    self._exits[int(message["exited"])] = int(message["code"])
                    self._changed.notify_all()
        self._started.put(None)  # the server is gone: no more answers
        self._ready.set()

    def spawn(self, argv: list[str], log_path: str) -> int:
        """Start an agent process; its pid."""
        with self._lock:
            if not self._ready.wait(self._ready_timeout_s) or self._proc.poll() is not None:
                raise ForkServerError(f"the fork server is not running ({self._status()})")
            assert self._proc.stdin is not None
            try:
                self._proc.stdin.write(json.dumps({"argv": argv, "log": log_path}).encode())
                self._proc.stdin.write(b"\n")
                self._proc.stdin.flush()
            except BrokenPipeError:
                raise ForkServerError(f"the fork server is gone ({self._status()})") from None
            try:
                pid = self._started.get(timeout=30.0)
            except queue.Empty:
                raise ForkServerError(
                    f"the fork server does not answer ({self._status()})"
                ) from None
            if pid is None:
                raise ForkServerError(f"the fork server is gone ({self._status()})")
            return pid

    def exit_code(self, pid: int) -> int | None:
        """The exit code of a process it started (None while it runs)."""
        with self._changed:
            return self._exits.get(pid)

    def wait(self, pid: int, timeout_s: float) -> bool:
        """Until the process has ended (True), or `timeout_s` (False)."""
        with self._changed:
            return self._changed.wait_for(lambda: pid in self._exits, timeout_s)

    def _status(self) -> str:
        code = self._proc.poll()
        return "still starting" if code is None else f"it exited with code {code}"

    def close(self) -> None:
        """End the server (its children are the caller's to stop first)."""
        if self._proc.stdin is not None:
            self._proc.stdin.close()
        try:
            self._proc.wait(timeout=5.0)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait(timeout=5.0)
        self._reader.join(timeout=5.0)
        if self._proc.stdout is not None:
            self._proc.stdout.close()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
