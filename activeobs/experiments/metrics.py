"""Metrics of one run, computed from its trace and the simulator's odometry."""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import msgspec

from activeobs.domain.facts import Fact
from activeobs.runtime.outcome import Outcome


class StepTime(msgspec.Struct, frozen=True):
    """Time spent for one task step, split as in the paper's Figs. 18-20."""

    label: str  # e.g. "fetch(book_1, shelf_1)"
    task_s: float
    verify_s: float
    search_s: float


class RunMetrics(msgspec.Struct, frozen=True):
    scheme: str
    seed: int
    success: bool
    deliveries: int
    deliveries_planned: int
    path_length_m: float
    total_time_s: float
    task_time_s: float
    verify_time_s: float
    search_time_s: float
    failed_task_behaviors: int
    observations: dict[str, int]
    replans: int
    deadline_overruns: int
    messages: int
    steps: tuple[StepTime, ...]
    reason: str
    outcome: str = "succeeded"  # an activeobs.runtime.outcome.Outcome value
    # Done, then moved off its destination by someone else: not where its goal put it at the end.
    undone: tuple[str, ...] = ()


# The message types the metrics read: a trace's other records can be left undecoded.
METRIC_MESSAGE_TYPES = ("behavior_event", "task_done", "task_sequence", "run_finished")


@dataclass
class _Interval:
    category: str
    name: str
    args: tuple[str, ...]
    start_s: float
    end_s: float | None = None
    failed: bool = False
    max_s: float | None = None
    suspended_s: float = 0.0


def behavior_intervals(records: list[dict[str, Any]]) -> list[_Interval]:
    """Start-to-end intervals of every behavior, in start order."""
    open_: dict[str, _Interval] = {}
    done: list[_Interval] = []
    for rec in records:
        msg = rec["msg"]
        if msg.get("type") != "behavior_event":
            continue
        bid, event, t = msg["behavior_id"], msg["event"], msg["t_s"]
        if event == "start":
            open_[bid] = _Interval(
                msg["category"], msg["name"], tuple(msg["args"]), t, max_s=msg["max_duration_s"]
            )
        elif event in ("end", "fail", "cancel") and bid in open_:
            interval = open_.pop(bid)
            interval.end_s = t
            interval.failed = event == "fail"
            done.append(interval)
    for interval in open_.values():
        done.append(interval)
    done.sort(key=lambda i: i.start_s)
    return done


def compute_metrics(
    records: list[dict[str, Any]],
    *,
    scheme: str,
    seed: int,
    path_length_m: float,
    end_s: float,
    messages: int,
    tasks: tuple[Fact, ...],
    outcome: Outcome,
    reason: str,
    final_places: Mapping[str, str | None] | None = None,
) -> RunMetrics:
    """Metrics of a run from its trace alone, whether it finished or not.

    Deliveries are the tasks the robot made true (`task_done` records). Observation
    time is split over the task steps it happened during (or waited for); time observing after
    the last task step goes to a last bucket of its own. Overruns count every behavior that has
    a maximum execution time, observations included, and ran longer.
    """
    intervals = behavior_intervals(records)
    tasks_run = [i for i in intervals if i.category == "task"]
    observations = [i for i in intervals if i.category == "observation"]

    def ended(interval: _Interval) -> float:
        return interval.end_s if interval.end_s is not None else end_s

    # Attribute each observation to the task step it served: the one running (suspended) or
    # waiting when it happened, that is the first task step ending after it ends.
    per_step: list[dict[str, float]] = [{"verify": 0.0, "search": 0.0} for _ in tasks_run]
    after_last = {"verify": 0.0, "search": 0.0}
    for obs in observations:
        end = ended(obs)
        idx = next((k for k, t in enumerate(tasks_run) if ended(t) >= end), None)
        bucket = per_step[idx] if idx is not None else after_last
        bucket[obs.name] = bucket.get(obs.name, 0.0) + (end - obs.start_s)
    steps: list[StepTime] = []
    for task, extra in zip(tasks_run, per_step, strict=True):
        end = ended(task)
        inside = sum(
            (min(ended(o), end) - max(o.start_s, task.start_s))
            for o in observations
            if o.start_s < end and ended(o) > task.start_s
        )
        task_s = max(0.0, (end - task.start_s) - inside)
        label = f"{task.name}({', '.join(a for a in task.args if a != 'here')})"
        steps.append(
            StepTime(label, round(task_s, 3), round(extra["verify"], 3), round(extra["search"], 3))
        )
    if any(after_last.values()):
        steps.append(
            StepTime(
                "after the last task step",
                0.0,
                round(after_last["verify"], 3),
                round(after_last["search"], 3),
            )
        )
    overruns = sum(
        1 for i in intervals if i.max_s is not None and ended(i) - i.start_s > i.max_s + 1e-6
    )
    done_goals = {
        r["msg"]["task"]: tuple(r["msg"]["goal"]["args"])
        for r in records
        if r["msg"].get("type") == "task_done"
    }
    delivered = set(done_goals)
    # Moved away after it was done: somewhere its goal does not name (held or handed over
    # at the end is no place at all).
    undone = tuple(
        sorted(
            task
            for task, args in done_goals.items()
            if final_places is not None
            and final_places.get(task) is not None
            and final_places.get(task) not in args
        )
    )
    if undone:
        where = "its destination" if len(undone) == 1 else "their destinations"
        reason += f"; at the end {', '.join(undone)} had been moved off {where}"
    counts = Counter(o.name for o in observations)
    plans = sum(1 for r in records if r["msg"].get("type") == "task_sequence")
    finished = next((r["msg"] for r in records if r["msg"].get("type") == "run_finished"), None)
    return RunMetrics(
        scheme=scheme,
        seed=seed,
        success=outcome is Outcome.SUCCEEDED,
        deliveries=len(delivered),
        deliveries_planned=len(tasks),
        path_length_m=round(path_length_m, 3),
        total_time_s=round(finished["t_s"] if finished else end_s, 3),
        task_time_s=round(sum(s.task_s for s in steps), 3),
        verify_time_s=round(sum(s.verify_s for s in steps), 3),
        search_time_s=round(sum(s.search_s for s in steps), 3),
        failed_task_behaviors=sum(1 for t in tasks_run if t.failed),
        observations=dict(sorted(counts.items())),
        replans=max(0, plans - 1),
        deadline_overruns=overruns,
        messages=messages,
        steps=tuple(steps),
        reason=reason,
        outcome=str(outcome),
        undone=undone,
    )
