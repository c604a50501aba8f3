"""The experiment's figures, remade from the result files alone.

- trajectories: each scheme's path on the map (the paper's Fig. 16)
- path_time: path length and time per scheme, mean and standard deviation (Figs. 17 and 21)
- step_times: time per task step, stacked task / verify / search, one panel per scheme
  (Figs. 18-20)
- timeline: when each behavior ran, with suspensions, one panel per scheme
"""

from __future__ import annotations

import json
import os
import statistics
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from activeobs.core.errors import ActiveObsError
from activeobs.experiments.experiment import RunRecord, load_records
from activeobs.experiments.metrics import behavior_intervals
from activeobs.scenario import load_scenario
from activeobs.scenario.schema import Scenario
from activeobs.viz.map_plot import draw_map

SCHEME_ORDER = ("active", "reactive", "accompanying", "oracle")
SCHEME_COLOURS = {
    "active": "#1b9e77",
    "reactive": "#d95f02",
    "accompanying": "#7570b3",
    "oracle": "#666666",
}
# The paper's colours for Figs. 18-20: task green, verify blue, search red.
KIND_COLOURS = {"task": "#4daf4a", "verify": "#377eb8", "search": "#e41a1c"}


def _ordered(schemes: Sequence[str]) -> list[str]:
    known = [s for s in SCHEME_ORDER if s in schemes]
    return known + sorted(s for s in schemes if s not in SCHEME_ORDER)


def _colour(scheme: str) -> str:
    return SCHEME_COLOURS.get(scheme, "#e7298a")


def _save(fig: Figure, out_dir: Path, stem: str) -> list[Path]:
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for fmt in ("png", "svg"):
        target = out_dir / f"{stem}.{fmt}"
        fd, tmp = tempfile.mkstemp(prefix=f".{stem}.", suffix=f".{fmt}", dir=out_dir)
        os.close(fd)
        try:
            metadata = {"Date": None} if fmt == "svg" else {"Software": None}
            fig.savefig(tmp, format=fmt, dpi=130, metadata=metadata)
            os.replace(tmp, target)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        written.append(target)
    return written


def _first_runs(records: Sequence[RunRecord]) -> dict[str, RunRecord]:
    first: dict[str, RunRecord] = {}
    for rec in sorted(records, key=lambda r: (r.metrics.scheme, r.metrics.seed)):
        first.setdefault(rec.metrics.scheme, rec)
    return first


def trajectories(records: Sequence[RunRecord], scenario: Scenario, out_dir: Path) -> list[Path]:
    first = _first_runs(records)
    schemes = _ordered(list(first))
    cols = 2 if len(schemes) > 1 else 1
    rows = (len(schemes) + cols - 1) // cols
    fig = Figure(figsize=(7.5 * cols, 5.2 * rows))
    FigureCanvasAgg(fig)
    for k, scheme in enumerate(schemes):
        ax = fig.add_subplot(rows, cols, k + 1)
        rec = first[scheme]
        draw_map(ax, scenario, trajectory=rec.trajectory, show_access_poses=False, legend=k == 0)
        m = rec.metrics
        ax.set_title(
            f"{scheme}: {m.path_length_m:.1f} m, {m.total_time_s:.0f} s (seed {m.seed})",
            color=_colour(scheme),
            fontweight="bold",
        )
    fig.suptitle("Robot trajectories (one run per scheme)")
    fig.tight_layout()
    return _save(fig, out_dir, "trajectories")


def path_time(records: Sequence[RunRecord], out_dir: Path) -> list[Path]:
    by: dict[str, list[RunRecord]] = {}
    for rec in records:
        by.setdefault(rec.metrics.scheme, []).append(rec)
    schemes = _ordered(list(by))
    fig = Figure(figsize=(10, 4.2))
    FigureCanvasAgg(fig)
    for k, (what, unit, attr) in enumerate(
        (("Path length", "m", "path_length_m"), ("Time", "s", "total_time_s"))
    ):
        ax = fig.add_subplot(1, 2, k + 1)
        means, sds = [], []
        for scheme in schemes:
            values = [float(getattr(r.metrics, attr)) for r in by[scheme]]
            means.append(statistics.fmean(values))
            sds.append(statistics.stdev(values) if len(values) > 1 else 0.0)
        bars = ax.bar(schemes, means, yerr=sds, capsize=6, color=[_colour(s) for s in schemes])
        for bar, mean in zip(bars, means, strict=True):
            ax.annotate(
                f"{mean:.1f}",
                (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                ha="center",
                va="bottom",
                xytext=(0, 3),
                textcoords="offset points",
            )
        ax.set_ylabel(f"{what} ({unit})")
        ax.set_title(f"{what}, mean ± sd over {len(by[schemes[0]])} runs")
        ax.spines[["top", "right"]].set_visible(False)
    fig.tight_layout()
    return _save(fig, out_dir, "path_time")


def step_times(records: Sequence[RunRecord], out_dir: Path) -> list[Path]:
    first = _first_runs(records)
    schemes = _ordered(list(first))
    fig = Figure(figsize=(11, 3.3 * len(schemes)))
    FigureCanvasAgg(fig)
    top = max(
        (s.task_s + s.verify_s + s.search_s for r in first.values() for s in r.metrics.steps),
        default=1.0,
    )
    for k, scheme in enumerate(schemes):
        ax: Axes = fig.add_subplot(len(schemes), 1, k + 1)
        steps = first[scheme].metrics.steps
        x = list(range(len(steps)))
        task = [s.task_s for s in steps]
        verify = [s.verify_s for s in steps]
        search = [s.search_s for s in steps]
        # Bottom to top in the order they ran: observations before or during the task behavior.
        ax.bar(x, verify, color=KIND_COLOURS["verify"], label="verify")
        ax.bar(x, search, bottom=verify, color=KIND_COLOURS["search"], label="search")
        ax.bar(
            x,
            task,
            bottom=[v + s for v, s in zip(verify, search, strict=True)],
            color=KIND_COLOURS["task"],
            label="task behavior",
        )
        ax.set_xticks(x, [s.label for s in steps], rotation=30, ha="right", fontsize=8)
        ax.set_ylim(0, top * 1.1)
        ax.set_ylabel("time (s)")
        m = first[scheme].metrics
        ax.set_title(
            f"{scheme}: time per task step (total {m.total_time_s:.0f} s)",
            color=_colour(scheme),
            fontweight="bold",
        )
        ax.spines[["top", "right"]].set_visible(False)
        if k == 0:
            ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return _save(fig, out_dir, "step_times")


def _trace_records(path: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def timeline(records: Sequence[RunRecord], trace_dir: Path, out_dir: Path) -> list[Path]:
    first = _first_runs(records)
    schemes = _ordered(list(first))
    lanes = ["goto_shelf", "goto_table", "fetch", "place", "verify", "search"]
    fig = Figure(figsize=(12, 2.3 * len(schemes) + 0.6))
    FigureCanvasAgg(fig)
    end = max(r.metrics.total_time_s for r in first.values())
    for k, scheme in enumerate(schemes):
        ax = fig.add_subplot(len(schemes), 1, k + 1)
        m = first[scheme].metrics
        trace_path = trace_dir / f"{scheme}-{m.seed}.jsonl"
        if not trace_path.is_file():
            raise ActiveObsError(f"{trace_path}: trace missing; rerun the experiment")
        trace = _trace_records(trace_path)
        for interval in behavior_intervals(trace):
            lane = lanes.index(interval.name) if interval.name in lanes else len(lanes) - 1
            stop = interval.end_s if interval.end_s is not None else m.total_time_s
            kind = "task" if interval.category == "task" else interval.name
            ax.broken_barh(
                [(interval.start_s, stop - interval.start_s)],
                (lane - 0.4, 0.8),
                facecolors=KIND_COLOURS.get(kind, "#999999"),
                edgecolors="black" if interval.failed else "none",
                hatch="xx" if interval.failed else None,
                linewidth=0.8,
            )
        ax.set_yticks(range(len(lanes)), lanes, fontsize=8)
        ax.set_xlim(0, end * 1.02)
        ax.invert_yaxis()
        ax.set_title(
            f"{scheme}: behaviors over time", color=_colour(scheme), fontweight="bold", fontsize=10
        )
        ax.grid(axis="x", alpha=0.3)
        if k == len(schemes) - 1:
            ax.set_xlabel("virtual time (s)")
    fig.legend(
        handles=[
            Patch(color=KIND_COLOURS["task"], label="task behavior"),
            Patch(color=KIND_COLOURS["verify"], label="verify"),
            Patch(color=KIND_COLOURS["search"], label="search"),
            Patch(facecolor="white", edgecolor="black", hatch="xx", label="failed"),
        ],
        loc="upper right",
        ncol=4,
        fontsize=8,
    )
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    return _save(fig, out_dir, "timeline")


def make_figures(out_dir: Path) -> list[Path]:
    """Remake every figure from an experiment folder."""
    records = load_records(out_dir)
    if not records:
        raise ActiveObsError(f"{out_dir}: no finished runs to plot")
    scenario_file = out_dir / "scenario.yaml"
    if not scenario_file.is_file():
        raise ActiveObsError(f"{scenario_file}: missing; it is written by the experiment")
    scenario = load_scenario(scenario_file)
    figures_dir = out_dir / "figures"
    written = []
    written += trajectories(records, scenario, figures_dir)
    written += path_time(records, figures_dir)
    written += step_times(records, figures_dir)
    written += timeline(records, out_dir / "traces", figures_dir)
    return written
