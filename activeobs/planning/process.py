"""Run one planner component as a child process with a hard deadline.

The child gets its own session (so a terminal's Ctrl-C reaches only us, and we decide), and on
every way out of `run_until` -- normal exit, deadline, or an exception in this process such as
KeyboardInterrupt -- it is dead and reaped before we return. The planner components run here
(the Fast Downward translator and search binary, pyperplan) do not fork children of their own,
which is why they are run directly instead of through a driver script: a killed driver would
orphan its children, and orphans are reaped by PID 1, which in a container often never does.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO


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
