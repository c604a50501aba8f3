"""Mutation fuzzing of the packaged scenarios: counts per class, and every bug found.

Each mutant (`activeobs.scenario.fuzz`) is validated; an accepted one is run once (the schemes
in turn) with a virtual-time cap and a wall-clock limit. The classes: rejected (one line per
problem, naming the file), unclear (a rejection that is not), and for accepted mutants how the
run ended: succeeded, an explained failure, stalled, capped, crashed (an agent raised), a
traceback (an exception that reached the caller, in validation or in the run) or hung (over the
wall-clock limit). Done when: zero unclear, crashed, traceback and hung.

    python benchmarks/bench_fuzz.py [--count 1000] [--seed 1] [--jobs 2] [--max-time-s 3600]
"""

from __future__ import annotations

import argparse
import collections
import time
from concurrent.futures import ProcessPoolExecutor

from activeobs.scenario.fuzz import Mutant, Verdict, fuzz_one, mutants

_Row = tuple[int, str, tuple[str, ...], str, str, float]

_OPTIONS: dict[str, float] = {}


def _init(max_time_s: float, wall_s: float) -> None:
    _OPTIONS.update(max_time_s=max_time_s, wall_s=wall_s)


def _one(mutant: Mutant) -> _Row:
    result = fuzz_one(mutant, max_time_s=_OPTIONS["max_time_s"], wall_s=_OPTIONS["wall_s"])
    return (mutant.index, mutant.base, mutant.mutations, result.verdict.value, result.detail,
            result.seconds)  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--count", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--max-time-s", type=float, default=3600.0, help="virtual-time cap")
    parser.add_argument("--wall-s", type=float, default=120.0, help="wall-clock limit per run")
    args = parser.parse_args()
    start = time.perf_counter()
    rows: list[_Row] = []
    with ProcessPoolExecutor(
        max_workers=args.jobs, initializer=_init, initargs=(args.max_time_s, args.wall_s)
    ) as pool:
        for row in pool.map(_one, mutants(args.seed, args.count), chunksize=4):
            rows.append(row)
    wall_s = time.perf_counter() - start
    counts = collections.Counter(Verdict(r[3]) for r in rows)
    accepted = sum(n for v, n in counts.items() if v not in (Verdict.REJECTED, Verdict.UNCLEAR))
    print(
        f"{len(rows)} mutants of the packaged scenarios (seed {args.seed}), {args.jobs} jobs, "
        f"runs capped at {args.max_time_s:g} s virtual, {args.wall_s:g} s wall"
    )
    labels = {
        Verdict.REJECTED: "rejected (one line per problem)",
        Verdict.UNCLEAR: "rejected unclearly",
        Verdict.SUCCEEDED: "accepted and succeeded",
        Verdict.FAILED: "accepted, explained failure",
        Verdict.STALLED: "accepted, stalled",
        Verdict.CAPPED: "accepted, capped",
        Verdict.CRASHED: "accepted, crashed",
        Verdict.TRACEBACK: "traceback",
        Verdict.HUNG: "accepted, hung",
    }
    for verdict, label in labels.items():
        print(f"  {label:<34} {counts.get(verdict, 0):>6}")
    print(f"  {'accepted (all run)':<34} {accepted:>6}")
    slowest = max(rows, key=lambda r: r[5])
    print(f"wall time {wall_s:.1f} s; slowest mutant {slowest[0]} ({slowest[5]:.1f} s)")
    for index, base, done, verdict, detail, seconds in rows:
        if Verdict(verdict).is_bug:
            print(
                f"BUG {verdict} mutant {index} of {base} {list(done)} ({seconds:.1f} s): {detail}"
            )


if __name__ == "__main__":
    main()
