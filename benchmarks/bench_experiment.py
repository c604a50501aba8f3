"""Wall time of the whole default experiment: 4 schemes x 10 runs on the library scenario.

    python benchmarks/bench_experiment.py [--runs 10] [--jobs 1,2] [--repeats 3] [--profile N]

Each measurement runs in a fresh Python process, as `activeobs experiment` would: imports,
`run_experiment` into a temporary folder, then `make_figures` on it. It prints the time of each
part and the totals without and with the figures, the best and the median of `--repeats`
processes (the machine may be shared: the best is the least disturbed). `--profile N` also
profiles one in-process experiment (jobs=1) and prints the N functions with the most
cumulative time, then the time by area of the code.
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SCHEMES = ("active", "reactive", "accompanying", "oracle")


def one(runs: int, jobs: int) -> dict[str, float]:
    """One measurement, in this (fresh) process."""
    t0 = time.perf_counter()
    from activeobs.experiments.experiment import run_experiment
    from activeobs.scenario import load_scenario
    from activeobs.viz.figures import make_figures

    scenario = load_scenario("library")
    t1 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        run_experiment(scenario, SCHEMES, runs=runs, out_dir=out, jobs=jobs)
        t2 = time.perf_counter()
        make_figures(out)
        t3 = time.perf_counter()
    return {"import_s": t1 - t0, "runs_s": t2 - t1, "figures_s": t3 - t2}


def measure(runs: int, jobs: int) -> dict[str, float]:
    start = time.perf_counter()
    child = subprocess.run(
        [sys.executable, __file__, "--child", "--runs", str(runs), "--jobs", str(jobs)],
        check=True,
        capture_output=True,
        text=True,
    )
    parts: dict[str, float] = json.loads(child.stdout.strip().splitlines()[-1])
    # Interpreter start-up and exit count too: they are part of what a user waits for.
    parts["process_s"] = time.perf_counter() - start
    return parts


def report(runs: int, jobs: int, samples: list[dict[str, float]]) -> None:
    def stat(key: str) -> str:
        values = [s[key] for s in samples]
        return f"{min(values):5.2f} / {statistics.median(values):5.2f}"

    for s in samples:
        s["without_s"] = s["process_s"] - s["figures_s"]
    print(
        f"jobs={jobs}: {len(SCHEMES)} schemes x {runs} runs, best / median of {len(samples)} "
        f"(s): imports {stat('import_s')}, runs {stat('runs_s')}, figures {stat('figures_s')}"
    )
    print(
        f"        whole process without figures {stat('without_s')}, "
        f"with figures {stat('process_s')}"
    )


def profile(runs: int, top: int) -> None:
    from activeobs.experiments.experiment import run_experiment
    from activeobs.scenario import load_scenario

    scenario = load_scenario("library")
    profiler = cProfile.Profile()
    with tempfile.TemporaryDirectory() as tmp:
        profiler.enable()
        run_experiment(scenario, SCHEMES, runs=runs, out_dir=Path(tmp), jobs=1)
        profiler.disable()
    stats = pstats.Stats(profiler)
    stats.sort_stats("cumulative").print_stats(top)
    # Own time by area: activeobs subpackage, or the third-party package.
    by_area: dict[str, float] = {}
    raw: dict[tuple[str, int, str], tuple[int, int, float, float, object]] = stats.stats  # type: ignore[attr-defined]
    for (filename, _, _), (_, _, own_s, _, _) in raw.items():
        path = Path(filename)
        parts = path.parts
        if "activeobs" in parts:
            i = len(parts) - 1 - parts[::-1].index("activeobs")
            area = "/".join(parts[i : i + 2])
        elif "site-packages" in parts:
            area = parts[parts.index("site-packages") + 1]
        else:
            area = "python stdlib / builtins"
        by_area[area] = by_area.get(area, 0.0) + own_s
    total_s = sum(by_area.values())
    print(f"own time by area (profiled, {total_s:.2f} s in all):")
    for area, own_s in sorted(by_area.items(), key=lambda kv: -kv[1])[:15]:
        print(f"  {own_s:6.2f} s  {100 * own_s / total_s:5.1f} %  {area}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10)
    parser.add_argument("--jobs", default="1,2", help="comma-separated worker counts")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--profile", type=int, default=0, metavar="N")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(one(args.runs, int(args.jobs))))
        return
    for jobs in (int(j) for j in args.jobs.split(",")):
        report(args.runs, jobs, [measure(args.runs, jobs) for _ in range(args.repeats)])
    if args.profile:
        profile(args.runs, args.profile)


if __name__ == "__main__":
    main()
