"""Time per call of the knowledge base's hot operations with 100 and 10,000 facts.

- tell: re-observing a random believed fact (with one staleness threshold scheduled, as the
  knowledge agent runs), and moving a book (a retraction plus an assertion);
- confidence: reading a random fact's confidence;
- due_crossings: asking for the facts that went stale while the clock sweeps the window in
  which they all cross the threshold (due/call: facts returned per call).

    python benchmarks/bench_knowledge.py [--calls 20000]
"""

from __future__ import annotations

import argparse
import random
import time
from collections.abc import Callable

from activeobs.domain.facts import Fact
from activeobs.knowledge import ExponentialDecay, KnowledgeBase, Source

THRESHOLD = 0.6


def on(book: str, place: str) -> Fact:
    """The library domain's location fact."""
    return Fact("on", (book, place))


def populated(n_facts: int, rng: random.Random) -> tuple[KnowledgeBase, list[Fact]]:
    kb = KnowledgeBase(ExponentialDecay({"on": 600.0}, default_half_life_s=600.0))
    facts = [on(f"book_{i}", f"shelf_{i % 50}") for i in range(n_facts)]
    for fact in facts:
        kb.tell(fact, t_s=-rng.uniform(0.0, 900.0), source=Source.PRIOR, confidence=0.9)
    kb.due_crossings(-1e9, THRESHOLD)  # schedule the threshold, as the knowledge agent does
    return kb, facts


def per_call_us(calls: int, body: Callable[[int], object]) -> float:
    start = time.perf_counter()
    for i in range(calls):
        body(i)
    return (time.perf_counter() - start) / calls * 1e6


def bench(n_facts: int, calls: int) -> str:
    """One table row: microseconds per call of each operation."""
    rng = random.Random(1)
    picks = [rng.randrange(n_facts) for _ in range(calls)]

    kb, facts = populated(n_facts, random.Random(2))

    def refresh(i: int) -> object:
        return kb.tell(facts[picks[i]], t_s=float(i), source=Source.OBSERVED, confidence=0.9)

    refresh_us = per_call_us(calls, refresh)

    kb, facts = populated(n_facts, random.Random(2))

    def read(i: int) -> object:
        return kb.confidence(facts[picks[i]], float(i))

    read_us = per_call_us(calls, read)

    def move(i: int) -> object:
        book = f"book_{picks[i]}"
        return kb.tell(on(book, f"shelf_{i % 50}"), t_s=float(i), source=Source.OBSERVED)

    move_us = per_call_us(calls, move)

    # Prior facts were seen in the last 900 s with confidence 0.9: they cross 0.6 between
    # t = -549 s and t = 351 s. Sweep that window so that every call has work to do.
    kb, facts = populated(n_facts, random.Random(2))
    step_s = 900.0 / calls
    due_counts: list[int] = []

    def due(i: int) -> object:
        found = kb.due_crossings(-549.0 + step_s * i, THRESHOLD)
        due_counts.append(len(found))
        return found

    due_us = per_call_us(calls, due)
    return (
        f"{n_facts:>6} {refresh_us:>15.2f} {move_us:>12.2f} {read_us:>11.2f} "
        f"{due_us:>14.2f} {sum(due_counts) / calls:>9.3f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20_000)
    args = parser.parse_args()
    calls: int = args.calls

    print(f"knowledge base, {calls} calls each, microseconds per call")
    print(
        f"{'facts':>6} {'tell (refresh)':>15} {'tell (move)':>12} {'confidence':>11} "
        f"{'due_crossings':>14} {'due/call':>9}"
    )
    for n_facts in (100, 10_000):
        print(bench(n_facts, calls))


if __name__ == "__main__":
    main()
