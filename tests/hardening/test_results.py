"""Results that cannot be silently wrong (issue #11, "Result integrity").

Each failure class is reproduced on a finished experiment: a result file swapped for another
seed's or scheme's, truncated or garbage; a trace deleted, cut at a line boundary or emptied;
lines of a trace that are not trace records; and a SIGKILL of `experiment --jobs 2` or of
`benchmark random --jobs 2`."""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import msgspec
import pytest
from typer.testing import CliRunner

from activeobs import __version__
from activeobs.cli.main import app
from activeobs.experiments.experiment import (
    RunKey,
    load_record,
    run_experiment,
    run_path,
    scenario_sha256,
    trace_path,
)
from activeobs.experiments.run import run_scenario
from activeobs.runtime.trace import TRACE_END_TOPIC, load_trace
from activeobs.scenario import Scenario, load_scenario

SCENARIO_FILE = Path(__file__).resolve().parent.parent / "scenarios" / "missing_book.yaml"
SCHEMES = ("active", "reactive")
RUNS = 2
SEED = 3  # missing_book.yaml's
ACTIVE = RunKey("active", SEED)
runner = CliRunner()


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    loaded = load_scenario(SCENARIO_FILE)
    assert loaded.seed == SEED
    return loaded


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory, scenario: Scenario) -> Path:
    out = tmp_path_factory.mktemp("reference") / "exp"
    run_experiment(scenario, SCHEMES, runs=RUNS, out_dir=out)
    return out


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def _copy(reference: Path, tmp_path: Path) -> Path:
    out = tmp_path / "exp"
    shutil.copytree(reference, out)
    return out


def _resume(scenario: Scenario, out: Path) -> list[tuple[RunKey, str]]:
    redone: list[tuple[RunKey, str]] = []
    run_experiment(
        scenario, SCHEMES, runs=RUNS, out_dir=out, redo=lambda k, why: redone.append((k, why))
    )
    return redone


# --- what a result file records -------------------------------------------------------------


def test_each_result_file_records_scheme_seed_scenario_hash_and_version(
    reference: Path, scenario: Scenario
) -> None:
    for scheme in SCHEMES:
        for seed in (scenario.seed, scenario.seed + 1):
            raw = json.loads(run_path(reference, RunKey(scheme, seed)).read_bytes())
            assert raw["scheme"] == scheme and raw["seed"] == seed
            assert raw["version"] == __version__
            assert raw["scenario_sha256"] == scenario_sha256(scenario)
            assert len(raw["scenario_sha256"]) == 64


def test_the_scenario_hash_is_the_hash_of_the_recorded_scenario(
    reference: Path, scenario: Scenario
) -> None:
    import hashlib

    recorded = (reference / "scenario.yaml").read_bytes()
    assert hashlib.sha256(recorded).hexdigest() == scenario_sha256(scenario)


# --- resume recomputes what disagrees or cannot be read --------------------------------------


def test_a_result_swapped_for_another_seeds_is_recomputed(
    reference: Path, tmp_path: Path, scenario: Scenario
) -> None:
    out = _copy(reference, tmp_path)
    first, second = RunKey("active", scenario.seed), RunKey("active", scenario.seed + 1)
    shutil.copy(run_path(out, second), run_path(out, first))
    redone = _resume(scenario, out)
    assert redone == [
        (
            first,
            f"{run_path(out, first)}: holds the result of active seed {second.seed}, not its own",
        )
    ]
    assert _files(out) == _files(reference)
    rows = list(csv.DictReader(io.StringIO((out / "summary.csv").read_text())))
    assert sorted((r["scheme"], r["seed"]) for r in rows) == sorted(
        (s, str(scenario.seed + i)) for s in SCHEMES for i in range(RUNS)
    )  # not two `active,8` rows


def test_a_result_swapped_for_another_schemes_is_recomputed(
    reference: Path, tmp_path: Path, scenario: Scenario
) -> None:
    out = _copy(reference, tmp_path)
    active, reactive = RunKey("active", scenario.seed), RunKey("reactive", scenario.seed)
    shutil.copy(run_path(out, reactive), run_path(out, active))
    redone = _resume(scenario, out)
    assert [k for k, _ in redone] == [active]
    assert "holds the result of reactive seed" in redone[0][1]
    assert _files(out) == _files(reference)


def test_a_result_of_another_scenario_is_recomputed(
    reference: Path, tmp_path: Path, scenario: Scenario
) -> None:
    out = _copy(reference, tmp_path)
    key = RunKey("reactive", scenario.seed + 1)
    record = load_record(run_path(out, key))
    forged = msgspec.structs.replace(record, scenario_sha256="0" * 64)
    run_path(out, key).write_bytes(msgspec.json.encode(forged))
    redone = _resume(scenario, out)
    assert redone == [
        (
            key,
            f"{run_path(out, key)}: holds a result of another scenario (its scenario hash differs)",
        )
    ]
    assert _files(out) == _files(reference)


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (lambda b: b[:100], "not a run result (Input data was truncated)"),
        (lambda b: b"garbage\n", "not a run result (JSON is malformed"),
        (lambda b: b"", "not a run result"),
        (lambda b: b'{"metrics": 1}', "not a run result (Expected `object`, got `int`"),
    ],
    ids=["truncated", "garbage", "empty", "wrong-shape"],
)
def test_an_unreadable_result_is_recomputed(
    reference: Path, tmp_path: Path, scenario: Scenario, damage, reason: str
) -> None:
    out = _copy(reference, tmp_path)
    key = RunKey("reactive", scenario.seed)
    path = run_path(out, key)
    path.write_bytes(damage(path.read_bytes()))
    redone = _resume(scenario, out)  # was: ActiveObsError, exit code 2, never recomputed
    assert [k for k, _ in redone] == [key]
    assert redone[0][1].startswith(f"{path}: {reason}")
    assert _files(out) == _files(reference)


@pytest.mark.parametrize(
    ("damage", "reason"),
    [
        (None, "trace missing"),
        (
            lambda b: b"".join(b.splitlines(keepends=True)[:-1]),
            "incomplete trace (no closing record)",
        ),
        (
            lambda b: b"".join(b.splitlines(keepends=True)[:40]),
            "incomplete trace (no closing record)",
        ),
        (lambda b: b"", "incomplete trace (no closing record)"),
        (
            lambda b: b"".join(b.splitlines(keepends=True)[5:]),
            "incomplete trace (the closing record counts",
        ),
    ],
    ids=["deleted", "closing-cut", "cut-at-a-line", "emptied", "head-cut"],
)
def test_a_missing_or_incomplete_trace_is_recomputed(
    reference: Path, tmp_path: Path, scenario: Scenario, damage, reason: str
) -> None:
    out = _copy(reference, tmp_path)
    key = RunKey("active", scenario.seed + 1)
    path = trace_path(out, key)
    if damage is None:
        path.unlink()
    else:
        path.write_bytes(damage(path.read_bytes()))
    redone = _resume(scenario, out)  # was: a deleted trace was never recreated
    assert [k for k, _ in redone] == [key]
    assert redone[0][1].startswith(f"{path}: {reason}"), redone
    assert _files(out) == _files(reference)


def test_the_console_says_which_runs_were_recomputed(reference: Path, tmp_path: Path) -> None:
    out = _copy(reference, tmp_path)
    run_path(out, ACTIVE).write_bytes(b"x")
    why = "not a run result (JSON is malformed: invalid character (byte 0))"
    args = ["experiment", str(SCENARIO_FILE), "--schemes", ",".join(SCHEMES), "--runs", str(RUNS)]
    result = runner.invoke(app, [*args, "--out", str(out), "--no-figures"])
    assert result.exit_code in (0, 1), result.output
    lines = [line for line in result.stdout.splitlines() if line.startswith("recomputed ")]
    assert lines == [f"recomputed {ACTIVE.stem}: {run_path(out, ACTIVE)}: {why}"]


# --- traces end with a closing record ----------------------------------------------------------


def test_a_trace_ends_with_a_closing_record_counting_the_records(scenario: Scenario) -> None:
    artifacts = run_scenario(scenario, "active")
    lines = artifacts.trace.splitlines()
    last = json.loads(lines[-1])
    assert last["topic"] == TRACE_END_TOPIC
    assert last["msg"] == {
        "type": "trace_end",
        "records": len(lines) - 1,
        "outcome": artifacts.outcome.outcome.value,
        "end_s": last["t"],
    }
    # Not one more than before: the closing record is no message, and the metrics do not see it.
    assert artifacts.metrics.messages == artifacts.outcome.messages


def test_a_crashed_run_has_a_closed_trace_too(scenario: Scenario, tmp_path: Path) -> None:
    from activeobs.runtime.agent import Agent

    def broken(agents: list[Agent]) -> list[Agent]:
        def fail(now_s: float) -> None:
            raise RuntimeError("boom")

        agents[1].tick = fail  # type: ignore[method-assign]
        return agents

    artifacts = run_scenario(scenario, "active", host=broken)
    assert artifacts.outcome.outcome.value == "crashed"
    path = tmp_path / "t.jsonl"
    path.write_bytes(artifacts.trace)
    trace = load_trace(path)
    assert trace.complete and trace.end is not None and trace.end.outcome == "crashed"


def _cut_experiment(reference: Path, tmp_path: Path, how: str) -> tuple[Path, Path]:
    out = _copy(reference, tmp_path)
    path = trace_path(out, ACTIVE)
    lines = path.read_bytes().splitlines(keepends=True)
    path.write_bytes(b"" if how == "emptied" else b"".join(lines[: len(lines) // 2]))
    return out, path


@pytest.mark.parametrize("how", ["cut", "emptied"])
def test_plot_refuses_a_cut_or_emptied_trace(reference: Path, tmp_path: Path, how: str) -> None:
    out, path = _cut_experiment(reference, tmp_path, how)
    result = runner.invoke(app, ["plot", str(out)])
    assert result.exit_code == 2  # was 0, with figures of part of a run
    message = " ".join(result.stderr.split())
    expected = "empty: not a run trace" if how == "emptied" else "incomplete trace"
    assert str(path) in message and expected in message, message
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (out / "figures").exists()


def test_trace_refuses_an_incomplete_trace_unless_partial(reference: Path, tmp_path: Path) -> None:
    _, path = _cut_experiment(reference, tmp_path, "cut")
    result = runner.invoke(app, ["trace", str(path)])
    assert result.exit_code == 2 and result.stdout == ""
    assert "incomplete trace" in result.stderr and "--partial" in result.stderr
    partial = runner.invoke(app, ["trace", str(path), "--partial"])
    assert partial.exit_code == 1
    assert partial.stdout.splitlines()[-1].startswith(f"INCOMPLETE: {path}: incomplete trace")
    whole = runner.invoke(app, ["trace", str(trace_path(reference, ACTIVE))])
    assert whole.exit_code == 0, whole.output
    assert "INCOMPLETE" not in whole.stdout and "  RUN " in whole.stdout


_RECORD = '{"t":1.0,"seq":1,"topic":"a","from":"b","msg":%s}'
_EVENT = (
    '{"type":"behavior_event","behavior_id":"x","category":"task","name":"fetch","args":%s,'
    '"event":"start","t_s":1.0}'
)


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("7", "not a trace record: expected an object with t, seq, topic, from and msg, got a "
         "number"),
        ('"text"', "got a string"),
        ("[1, 2]", "got a list"),
        ("null", "got null"),
        (_RECORD % "3", "not a trace record: Expected `object`, got `int` - at `$.msg`"),
        (_RECORD % '"hello"', "Expected `object`, got `str` - at `$.msg`"),
        (_RECORD % (_EVENT % '"book_1"'), "Expected `array`, got `str` - at `$.msg.args`"),
        (_RECORD % '{"type":"no_such_message"}',
         "Invalid value 'no_such_message' - at `$.msg.type`"),
        ('{"t":1.0}', "Object missing required field"),
        ("[" * 100_000 + "]" * 100_000, "not a trace record: nested too deeply"),
        ('{"a":' * 100 + "1" + "}" * 100, "nested deeper than 64 levels"),
        ("{not json", "not a JSON trace line"),
    ],
    ids=["number", "string", "list", "null", "msg-int", "msg-str", "args-str", "unknown-type",
         "missing-fields", "deep-list", "deep-object", "not-json"],
)  # fmt: skip
def test_trace_rejects_a_line_that_is_not_a_trace_record_with_its_number(
    reference: Path, tmp_path: Path, line: str, message: str
) -> None:
    good = trace_path(reference, ACTIVE).read_bytes().splitlines(keepends=True)
    path = tmp_path / "bad.jsonl"
    path.write_bytes(b"".join(good[:3]) + line.encode() + b"\n" + b"".join(good[3:]))
    result = runner.invoke(app, ["trace", str(path)])
    assert result.exit_code == 2, result.output  # was a traceback
    assert result.stdout == ""
    assert result.stderr.startswith(f"{path}:4: ")
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_trace_says_so_on_an_empty_file(tmp_path: Path) -> None:
    for text in ("", "\n\n"):
        path = tmp_path / "empty.jsonl"
        path.write_text(text)
        result = runner.invoke(app, ["trace", str(path)])
        assert result.exit_code == 2  # was 0, printing nothing
        assert result.stderr == f"{path}: empty: not a run trace (no record)\n"


def test_trace_refuses_a_record_after_the_closing_record(reference: Path, tmp_path: Path) -> None:
    good = trace_path(reference, ACTIVE).read_bytes().splitlines(keepends=True)
    path = tmp_path / "more.jsonl"
    path.write_bytes(b"".join(good) + good[0])
    result = runner.invoke(app, ["trace", str(path)])
    assert result.exit_code == 2
    assert result.stderr == f"{path}:{len(good) + 1}: a record after the closing record\n"


# --- workers die with their parent ------------------------------------------------------------


def _process_table() -> dict[int, tuple[int, str]]:
    """pid -> (parent pid, state) of every process, from /proc."""
    table: dict[int, tuple[int, str]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        table[int(entry.name)] = (int(fields[1]), fields[0])
    return table


def _descendants(pid: int) -> set[int]:
    table = _process_table()
    found: set[int] = set()
    frontier = {pid}
    while frontier:
        frontier = {
            p for p, (parent, state) in table.items() if parent in frontier and state != "Z"
        }
        found |= frontier
    return found


def _alive(pids: set[int]) -> set[int]:
    """Those of `pids` still running: a zombie is dead (its new parent may never reap it)."""
    table = _process_table()
    return {p for p in pids if p in table and table[p][1] != "Z"}


_POOLED = {
    "experiment": ("experiment", "warehouse", "--runs", "3", "--schemes", "active,reactive"),
    "benchmark": ("benchmark", "random", "--layouts", "8", "--seed", "1"),
}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="parent-death signal: Linux")
@pytest.mark.parametrize("command_name", sorted(_POOLED))
def test_sigkill_of_jobs_2_leaves_no_worker_alive(tmp_path: Path, command_name: str) -> None:
    out = tmp_path / "exp"
    command = [
        *(sys.executable, "-m", "activeobs.cli", *_POOLED[command_name]),
        *("--jobs", "2", "--out", str(out), "--no-figures"),
    ]
    proc = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60.0
        workers: set[int] = set()
        while time.monotonic() < deadline and proc.poll() is None:
            workers = _descendants(proc.pid)
            # Both workers started, and working: mid-run, before any result is written.
            if len([p for p in workers if _process_table().get(p, (0, ""))[0] == proc.pid]) >= 2:
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the experiment ended before the test could kill it"
        time.sleep(0.5)
        workers = _descendants(proc.pid)
        assert len(workers) >= 2, workers
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        gone_by = time.monotonic() + 5.0
        while _alive(workers) and time.monotonic() < gone_by:
            time.sleep(0.05)
        left = _alive(workers)
        assert not left, f"still alive after 5 s: {sorted(left)}"  # was: 18 minutes and more
        done = set((out / "runs").glob("*.json")) if (out / "runs").is_dir() else set()
        time.sleep(1.0)
        after = set((out / "runs").glob("*.json")) if (out / "runs").is_dir() else set()
        assert after == done  # nobody is writing results any more
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for pid in _alive(workers):  # only if the test failed: leave nothing behind
            os.kill(pid, signal.SIGKILL)
