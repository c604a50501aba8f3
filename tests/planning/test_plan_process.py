"""Child processes with a deadline: killed and reaped on every way out."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

from activeobs.planning.process import run_until


def _exists(pid: int) -> bool:
    """True while /proc has an entry for `pid`, zombies included."""
    return Path(f"/proc/{pid}").exists()


def test_a_process_that_exits_in_time_reports_its_output(tmp_path: Path) -> None:
    (tmp_path / "in.txt").write_text("from stdin")
    outcome = run_until(
        [sys.executable, "-c", "import sys; print(sys.stdin.read()); sys.exit(3)"],
        deadline_s=time.monotonic() + 30.0,
        cwd=tmp_path,
        stdin_path=tmp_path / "in.txt",
    )
    assert outcome.returncode == 3
    assert not outcome.timed_out
    assert outcome.stdout.strip() == "from stdin"
    assert not _exists(outcome.pid)


def test_a_process_past_its_deadline_is_killed_and_reaped(tmp_path: Path) -> None:
    outcome = run_until(
        [sys.executable, "-c", "import time; time.sleep(60)"],
        deadline_s=time.monotonic() + 0.2,
        cwd=tmp_path,
    )
    assert outcome.timed_out
    assert outcome.returncode is None
    assert not _exists(outcome.pid)


def test_an_interrupted_wait_kills_the_child(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    started: list[subprocess.Popen[bytes]] = []
    real_popen = subprocess.Popen

    def recording_popen(*args: Any, **kwargs: Any) -> subprocess.Popen[bytes]:
        proc = real_popen(*args, **kwargs)
        started.append(proc)
        return proc

    def interrupted(self: subprocess.Popen[bytes], timeout: float | None = None) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr("activeobs.planning.process.subprocess.Popen", recording_popen)
    monkeypatch.setattr(real_popen, "communicate", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_until(
            [sys.executable, "-c", "import time; time.sleep(60)"],
            deadline_s=time.monotonic() + 30.0,
            cwd=tmp_path,
        )
    (proc,) = started
    assert proc.returncode is not None  # waited for
    assert not _exists(proc.pid)
