"""Child processes with a deadline: killed and reaped on every way out."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from activeobs.planning import process
from activeobs.planning.process import ChildProcess, WarmModuleRunner, run_until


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


# -- children watched side by side ------------------------------------------------------------


def test_a_child_process_is_killed_and_reaped_on_leaving_its_block(tmp_path: Path) -> None:
    out, err = tmp_path / "out", tmp_path / "err"
    with ChildProcess(
        [sys.executable, "-c", "print('started', flush=True); import time; time.sleep(60)"],
        cwd=tmp_path,
        stdout_path=out,
        stderr_path=err,
    ) as child:
        assert not child.wait(time.monotonic() + 0.3)
        assert not child.done()
        pid = child.pid
    assert not _exists(pid)
    outcome = child.outcome()
    assert outcome.timed_out and outcome.stdout.strip() == "started"


def test_a_child_process_that_exits_reports_its_code(tmp_path: Path) -> None:
    (tmp_path / "in.txt").write_text("from stdin")
    with ChildProcess(
        [sys.executable, "-c", "import sys; print(sys.stdin.read()); sys.exit(4)"],
        cwd=tmp_path,
        stdin_path=tmp_path / "in.txt",
        stdout_path=tmp_path / "out",
        stderr_path=tmp_path / "err",
    ) as child:
        assert child.wait(time.monotonic() + 30.0) and child.done()
    outcome = child.outcome()
    assert outcome.returncode == 4 and outcome.stdout.strip() == "from stdin"
    assert not _exists(outcome.pid)


# -- the warm module runner --------------------------------------------------------------------


def _children_of(pid: int) -> set[int]:
    """Pids whose parent is `pid` (zombies too)."""
    found = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.add(int(entry.name))
    return found


@pytest.fixture
def runner() -> Iterator[WarmModuleRunner]:
    # `timeit` runs a statement given on its command line: any code, as `python -m` would.
    with WarmModuleRunner("timeit", python=sys.executable, env=dict(os.environ)) as warm:
        yield warm


def test_a_warm_module_runs_like_python_dash_m(runner: WarmModuleRunner, tmp_path: Path) -> None:
    code = "import os; open('out.txt', 'w').write(os.getcwd()); os._exit(3)"
    argv = ["-n", "1", "-r", "1", code]
    warm = runner.run(argv, deadline_s=time.monotonic() + 30.0, cwd=tmp_path)
    cold = run_until(
        [sys.executable, "-m", "timeit", *argv], deadline_s=time.monotonic() + 30.0, cwd=tmp_path
    )
    assert warm.returncode == cold.returncode == 3
    assert (tmp_path / "out.txt").read_text() == str(tmp_path)
    assert not _exists(warm.pid)
    assert warm.pid != runner.server_pid
    printed = runner.run(
        ["-n", "1", "-r", "1", "print('hello')"], deadline_s=time.monotonic() + 30.0, cwd=tmp_path
    )
    assert printed.returncode == 0 and "hello" in printed.stdout


def test_a_warm_module_exits_with_its_sys_exit_code(tmp_path: Path) -> None:
    argv = ["no-such-file.json"]  # json.tool's argparse exits with 2 and a message
    cold = run_until(
        [sys.executable, "-m", "json.tool", *argv], deadline_s=time.monotonic() + 30, cwd=tmp_path
    )
    with WarmModuleRunner("json.tool", python=sys.executable, env=dict(os.environ)) as runner:
        warm = runner.run(argv, deadline_s=time.monotonic() + 30.0, cwd=tmp_path)
    assert warm.returncode == cold.returncode == 2
    assert "no-such-file.json" in warm.stderr


def test_a_warm_child_past_its_deadline_is_killed_and_the_server_serves_on(
    runner: WarmModuleRunner, tmp_path: Path
) -> None:
    argv = ["-n", "1", "-r", "1", "import time; time.sleep(60)"]
    outcome = runner.run(argv, deadline_s=time.monotonic() + 0.3, cwd=tmp_path)
    assert outcome.timed_out
    assert not _exists(outcome.pid)
    server = runner.server_pid
    assert server is not None and _children_of(server) == set()
    again = runner.run(
        ["-n", "1", "-r", "1", "pass"], deadline_s=time.monotonic() + 30, cwd=tmp_path
    )
    assert again.returncode == 0
    assert runner.server_pid == server  # the same server, still warm


def test_an_interrupted_warm_call_kills_the_child(
    runner: WarmModuleRunner, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    runner.run(["-n", "1", "-r", "1", "pass"], deadline_s=time.monotonic() + 30, cwd=tmp_path)
    server = runner.server_pid
    assert server is not None
    real_read_line = process._read_line
    calls: list[int] = []

    def interrupted_once(*args: Any, **kwargs: Any) -> bytes | None:
        calls.append(1)
        if len(calls) == 1:
            time.sleep(0.2)  # the child is running by now
            assert _children_of(server) != set()
            raise KeyboardInterrupt
        return real_read_line(*args, **kwargs)

    monkeypatch.setattr(process, "_read_line", interrupted_once)
    with pytest.raises(KeyboardInterrupt):
        runner.run(
            ["-n", "1", "-r", "1", "import time; time.sleep(60)"],
            deadline_s=time.monotonic() + 30.0,
            cwd=tmp_path,
        )
    assert _children_of(server) == set()  # killed and reaped by the server
    assert runner.server_pid == server


def test_closing_the_runner_ends_the_server(tmp_path: Path) -> None:
    runner = WarmModuleRunner("timeit", python=sys.executable, env=dict(os.environ))
    assert runner.server_pid is None  # started on the first call
    runner.run(["-n", "1", "-r", "1", "pass"], deadline_s=time.monotonic() + 30, cwd=tmp_path)
    server = runner.server_pid
    assert server is not None and _exists(server)
    runner.close()
    assert runner.server_pid is None and not _exists(server)
    runner.close()  # twice is fine
