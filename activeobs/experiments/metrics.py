"""Metrics of one run, computed from its trace and the simulator's odometry."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Any

import msgspec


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
    deliveries_planned: int,
) -> RunMetrics:
    intervals = behavior_intervals(records)
    tasks = [i for i in intervals if i.category == "task"]
    observations = [i for i in intervals if i.category == "observation"]
    finished = next((r["msg"] for r in records if r["msg"].get("type") == "run_finished"), None)

    # Attribute each observation to the task step it served: the one running (suspended) or
    # waiting when it happened, that is the first task step ending after it starts.
    per_step: list[dict[str, float]] = [{"verify": 0.0, "search": 0.0} for _ in tasks]
    for obs in observations:
        end = obs.end_s if obs.end_s is not None else end_s
        idx = next(
            (k for k, t in enumerate(tasks) if (t.end_s if t.end_s is not None else end_s) >= end),
            None,
        )
        if idx is not None:
            per_step[idx][obs.name] = per_step[idx].get(obs.name, 0.0) + (end - obs.start_s)
    steps: list[StepTime] = []
    overruns = 0
    for task, extra in zip(tasks, per_step, strict=True):
        end = task.end_s if task.end_s is not None else end_s
        inside = sum(
            (min(o.end_s or end_s, end) - max(o.start_s, task.start_s))
            for o in observations
            if o.start_s < end and (o.end_s or end_s) > task.start_s
        )
        task_s = max(0.0, (end - task.start_s) - inside)
        if task.max_s is not None and end - task.start_s > task.max_s + 1e-6:
            overruns += 1
        label = f"{task.name}({', '.join(a for a in task.args if a != 'here')})"
        steps.append(
            StepTime(label, round(task_s, 3), round(extra["verify"], 3), round(extra["search"], 3))
        )
    counts = Counter(o.name for o in observations)
    plans = sum(1 for r in records if r["msg"].get("type") == "task_sequence")
    return RunMetrics(
        scheme=scheme,
        seed=seed,
        success=bool(finished and finished["success"]),
        deliveries=len(finished["delivered"]) if finished else 0,
        deliveries_planned=deliveries_planned,
        path_length_m=round(path_length_m, 3),
        total_time_s=round(finished["t_s"] if finished else end_s, 3),
        task_time_s=round(sum(s.task_s for s in steps), 3),
        verify_time_s=round(sum(s.verify_s for s in steps), 3),
        search_time_s=round(sum(s.search_s for s in steps), 3),
        failed_task_behaviors=sum(1 for t in tasks if t.failed),
        observations=dict(sorted(counts.items())),
        replans=max(0, plans - 1),
        deadline_overruns=overruns,
        messages=messages,
        steps=tuple(steps),
        reason=finished["reason"] if finished else "did not finish",
        outcome=(("succeeded" if finished["success"] else "failed") if finished else "capped"),
    )
