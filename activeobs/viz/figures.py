"""The experiment's figures, remade from the result files alone.

- trajectories: each scheme's path on the map, with its scans (the paper's Fig. 16)
- path_time: path length and time per scheme, mean and standard deviation (Figs. 17 and 21)
- step_times: time per task step, stacked task / verify / search, one panel per scheme
  (Figs. 18-20)
- timeline: when each behavior ran, with suspensions, failures and cancellations
- ablation (instead of path_time, when scheme specs carry options): time and path over the
  oracle per variant

Each `*_figure` function builds a matplotlib Figure (no pyplot state); `make_figures` saves them
as PNG (and SVG on request). Layouts use fixed margins rather than tight_layout: a layout pass
draws the whole figure once more, and these figures have known, fixed contents.
"""

from __future__ import annotations

import io
import math
import os
import statistics
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from itertools import repeat
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib import rc_context
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MultipleLocator

from activeobs.core.atomic import write_bytes_atomic
from activeobs.core.errors import ActiveObsError
from activeobs.domain.behaviors import ObservationKind
from activeobs.domains.registry import make_domain
from activeobs.experiments.experiment import RunKey, RunRecord, load_records, trace_path
from activeobs.runtime.trace import TraceError, load_trace
from activeobs.scenario import load_scenario
from activeobs.scenario.schema import Scenario
from activeobs.viz.map_plot import START_COLOUR, draw_map, place_colours
from activeobs.world.floorplan import FloorPlan

SCHEME_ORDER = ("active", "reactive", "accompanying", "oracle")
SCHEME_COLOURS = {
    "active": "#1b9e77",
    "reactive": "#d95f02",
    "accompanying": "#7570b3",
    "oracle": "#666666",
}
# The paper's colours for Figs. 18-20: task green, verify blue, search red.
KIND_COLOURS = {"task": "#4daf4a", "verify": "#377eb8", "search": "#e41a1c", "other": "#999999"}
PATH_COLOUR = "#2b2b2b"
END_COLOUR = "#111111"

# PNG by default; SVG (for papers: vector, text kept as text) on request, since drawing each
# format again costs as much as a third of the default experiment's figures.
FORMATS = ("png",)
ALL_FORMATS = ("png", "svg")
DPI = 130
# Titles at a fixed height above their axes, where matplotlib would put them (nothing is drawn
# above these axes): its automatic placement lays out every tick label once more per axes.
TITLE_Y = 1.0

# Marker sizes for the library's 16 m x 10 m room; other rooms scale them by their diagonal.
ARROW_SPACING_M = 2.0
ARROW_LENGTH_M = 0.34
ARROW_WIDTH_M = 0.26
VIEW_CONE_RANGE_M = 0.9
_REFERENCE_DIAGONAL_M = math.hypot(16.0, 10.0)

OBSERVATION_LANES = ("verify", "search")


# --- inputs -------------------------------------------------------------------------------------


@dataclass
class BehaviorSpan:
    """One behavior of a trace, from its start to its end, with the spans it was suspended."""

    behavior_id: str
    category: str  # task | observation
    name: str
    args: tuple[str, ...]
    start_s: float
    end_s: float | None = None
    outcome: str = "open"  # end | fail | cancel | withdraw | open (never ended)
    suspensions: list[tuple[float, float | None]] = field(default_factory=list)

    def segments(
        self, until_s: float
    ) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
        """(running, suspended) segments as (start, duration), open ends closed at `until_s`."""
        stop_s = self.end_s if self.end_s is not None else until_s
        running: list[tuple[float, float]] = []
        suspended: list[tuple[float, float]] = []
        cursor_s = self.start_s
        for from_s, to_s in self.suspensions:
            back_s = stop_s if to_s is None else min(to_s, stop_s)
            if from_s > cursor_s:
                running.append((cursor_s, from_s - cursor_s))
            if back_s > from_s:
                suspended.append((from_s, back_s - from_s))
            cursor_s = max(cursor_s, back_s)
        if stop_s > cursor_s:
            running.append((cursor_s, stop_s - cursor_s))
        return running, suspended


@dataclass(frozen=True)
class ScanMark:
    """Where the robot stood for one completed scan and which observation agent asked for it."""

    t_s: float
    x_m: float
    y_m: float
    yaw_rad: float
    kind: str  # verify | search | other
    places: tuple[str, ...]


@dataclass(frozen=True)
class TraceView:
    """What the figures need from a run trace."""

    behaviors: tuple[BehaviorSpan, ...]
    scans: tuple[ScanMark, ...]


_OBSERVATION_KINDS = frozenset(k.value for k in ObservationKind)
_END_EVENTS = frozenset({"end", "fail", "cancel", "withdraw"})


def _scan_kind(client: str) -> str:
    # Observation agents are named observation_exec.<kind>; anything else scanned for itself.
    prefix, _, kind = client.rpartition(".")
    return kind if prefix == "observation_exec" and kind in _OBSERVATION_KINDS else "other"


def trace_view(records: Sequence[Mapping[str, Any]]) -> TraceView:
    """Behaviors (with suspensions) and completed scans of one run, in trace order."""
    spans: dict[str, BehaviorSpan] = {}
    clients: dict[str, str] = {}
    scans: list[ScanMark] = []
    for rec in records:
        msg = rec["msg"]
        kind = msg.get("type")
        if kind == "behavior_event":
            _apply_behavior_event(spans, msg)
        elif kind == "skill_request" and msg["goal"].get("type") == "scan":
            clients[msg["goal_id"]] = msg["client"]
        elif kind == "bridged_result" and msg["goal"].get("type") == "scan":
            result = msg["result"]
            report = result.get("scan")
            if result["state"] != "succeeded" or report is None:
                continue
            pose = report["pose"]
            scans.append(
                ScanMark(
                    t_s=float(report["t_s"]),
                    x_m=float(pose["x_m"]),
                    y_m=float(pose["y_m"]),
                    yaw_rad=float(pose["yaw_rad"]),
                    kind=_scan_kind(clients.get(result["goal_id"], "")),
                    places=tuple(report["places_covered"]),
                )
            )
    ordered = sorted(spans.values(), key=lambda s: s.start_s)
    return TraceView(tuple(ordered), tuple(scans))


def _apply_behavior_event(spans: dict[str, BehaviorSpan], msg: Mapping[str, Any]) -> None:
    bid, event, t_s = msg["behavior_id"], msg["event"], float(msg["t_s"])
    if event == "start":
        spans[bid] = BehaviorSpan(bid, msg["category"], msg["name"], tuple(msg["args"]), t_s)
        return
    span = spans.get(bid)
    if span is None or span.outcome != "open":
        return
    if event == "suspend":
        span.suspensions.append((t_s, None))
    elif event == "resume" and span.suspensions and span.suspensions[-1][1] is None:
        span.suspensions[-1] = (span.suspensions[-1][0], t_s)
    elif event in _END_EVENTS:
        span.end_s = t_s
        span.outcome = event


def read_trace_view(path: Path) -> TraceView:
    """The view of a whole trace; ActiveObsError for a missing, malformed or incomplete one
    (a figure of part of a run would pass for the whole run)."""
    if not path.is_file():
        raise ActiveObsError(f"{path}: trace missing; rerun the experiment")
    try:
        trace = load_trace(path)
    except TraceError as exc:
        raise ActiveObsError(f"not a run trace: {exc}") from None
    incomplete = trace.incomplete_reason()
    if incomplete is not None:
        raise ActiveObsError(f"{incomplete}; rerun the experiment to redo it")
    return trace_view(trace.records)


def initial_object_places(scenario: Scenario) -> dict[str, str]:
    """The objects' true places when the run starts: `objects[].at` with the mover events at
    t = 0 applied in time order. As in the simulator, a move is skipped when the object is not
    at its `from` place."""
    places = {o.name: o.at for o in scenario.objects}
    for event in sorted(scenario.movers.events, key=lambda e: e.t_s):
        if event.t_s > 0.0:
            break
        if places.get(event.object) == event.from_place:
            places[event.object] = event.to_place
    return places


def _ordered(schemes: Sequence[str]) -> list[str]:
    known = [s for s in SCHEME_ORDER if s in schemes]
    return known + sorted(s for s in schemes if s not in SCHEME_ORDER)


def _colour(scheme: str) -> str:
    return SCHEME_COLOURS.get(scheme, "#e7298a")


def first_runs(records: Sequence[RunRecord]) -> dict[str, RunRecord]:
    """The lowest-seed run of each scheme: the one the per-run figures show."""
    first: dict[str, RunRecord] = {}
    for rec in sorted(records, key=lambda r: (r.metrics.scheme, r.metrics.seed)):
        first.setdefault(rec.metrics.scheme, rec)
    return first


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _new_figure(width_in: float, height_in: float) -> Figure:
    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    return fig


# --- trajectories -------------------------------------------------------------------------------


def direction_arrows(
    xy: npt.NDArray[np.float64], *, spacing_m: float = ARROW_SPACING_M, scale: float = 1.0
) -> list[npt.NDArray[np.float64]]:
    """Small triangles pointing along a polyline, one every `spacing_m` of path length, each
    `scale` times the default size."""
    if len(xy) < 2:
        return []
    deltas = np.diff(xy, axis=0)
    lengths = np.hypot(deltas[:, 0], deltas[:, 1])
    cumulative = np.concatenate(([0.0], np.cumsum(lengths)))
    # Strictly inside the path: summed segment lengths may overshoot its end by a rounding.
    targets = np.arange(spacing_m / 2.0, cumulative[-1] - 1e-9, spacing_m)
    # side="right" skips zero-length segments (the robot turning on the spot).
    index = np.clip(np.searchsorted(cumulative, targets, side="right") - 1, 0, len(lengths) - 1)
    triangles: list[npt.NDArray[np.float64]] = []
    for target, i in zip(targets, index, strict=True):
        if lengths[i] <= 1e-9:
            continue
        unit = deltas[i] / lengths[i]
        normal = np.array([-unit[1], unit[0]])
        centre = xy[i] + unit * (target - cumulative[i])
        tip = centre + unit * (0.6 * ARROW_LENGTH_M * scale)
        base = centre - unit * (0.4 * ARROW_LENGTH_M * scale)
        half = normal * (ARROW_WIDTH_M * scale / 2.0)
        triangles.append(np.array([tip, base + half, base - half]))
    return triangles


def view_sector(
    x_m: float, y_m: float, yaw_rad: float, fov_rad: float, radius_m: float = VIEW_CONE_RANGE_M
) -> npt.NDArray[np.float64]:
    """A circular sector (apex, arc): the camera's field of view, drawn short as an icon."""
    angles = yaw_rad + np.linspace(-fov_rad / 2.0, fov_rad / 2.0, 9)
    arc = np.column_stack((x_m + radius_m * np.cos(angles), y_m + radius_m * np.sin(angles)))
    return np.vstack(([x_m, y_m], arc))


_SECTOR_MARKER = [tuple(v) for v in view_sector(0.0, 0.0, math.pi / 2.0, math.radians(60.0), 1.0)]


def _draw_trajectory(
    ax: Axes, record: RunRecord, view: TraceView, fov_rad: float, scale: float
) -> None:
    """The path with heading arrows, a view sector at every scan, and the end marker."""
    xy = np.array([(p[1], p[2]) for p in record.trajectory], dtype=float).reshape(-1, 2)
    if len(xy) == 0:
        return
    ax.plot(xy[:, 0], xy[:, 1], color=PATH_COLOUR, lw=1.4, zorder=5, solid_joinstyle="round")
    arrows = direction_arrows(xy, spacing_m=ARROW_SPACING_M * scale, scale=scale)
    if arrows:
        ax.add_collection(
            PolyCollection(arrows, facecolors=PATH_COLOUR, edgecolors="none", zorder=6)
        )
    radius_m = VIEW_CONE_RANGE_M * scale
    for kind in ("verify", "search", "other"):
        sectors = [
            view_sector(s.x_m, s.y_m, s.yaw_rad, fov_rad, radius_m)
            for s in view.scans
            if s.kind == kind
        ]
        if sectors:
            ax.add_collection(
                PolyCollection(
                    sectors,
                    facecolors=KIND_COLOURS[kind],
                    edgecolors=KIND_COLOURS[kind],
                    linewidths=1.0,
                    alpha=0.55,
                    zorder=8,
                )
            )
    ax.plot(
        xy[-1, 0], xy[-1, 1], marker="*", ms=13, color=END_COLOUR, mec="white", mew=0.8, zorder=9
    )


def _trajectory_legend(scans_seen: set[str], scenario: Scenario) -> list[Any]:
    handles: list[Any] = [
        Patch(fc=colour, ec="black", label=type_name)
        for type_name, colour in place_colours(scenario).items()
    ]
    handles += [
        Line2D([], [], marker=">", ls="", color=START_COLOUR, ms=8, label="start"),
        Line2D([], [], marker="*", ls="", color=END_COLOUR, ms=11, label="end"),
        Line2D(
            [],
            [],
            color=PATH_COLOUR,
            marker=">",
            ms=6,
            markevery=[1],
            lw=1.4,
            label="path, heading",
        ),
    ]
    for kind, label in (
        ("verify", "scan by verify (pi_o)"),
        ("search", "scan by search (pi_s)"),
        ("other", "other scan"),
    ):
        if kind in scans_seen:
            handles.append(
                Line2D(
                    [],
                    [],
                    marker="v",
                    ls="",
                    ms=9,
                    mfc=KIND_COLOURS[kind],
                    mec="black",
                    label=label,
                )
            )
    handles.append(Line2D([], [], marker="s", ls="", mfc="#8e44ad", mec="white", label="object"))
    return handles


def trajectories_figure(
    records: Sequence[RunRecord], scenario: Scenario, views: Mapping[str, TraceView]
) -> Figure:
    """One map panel per scheme (its lowest-seed run): the objects at their true places at t = 0,
    the path with heading arrows, start and end, and the camera's field of view at every scan."""
    first = first_runs(records)
    schemes = _ordered(list(first))
    cols = 2 if len(schemes) > 1 else 1
    rows = (len(schemes) + cols - 1) // cols
    room = scenario.world.room
    # Axes boxes sized to the map's aspect (draw_map's limits), so no space is lost around them.
    axes_w_in = 6.2
    axes_h_in = axes_w_in * (room.height_m + 1.6) / (room.width_m + 1.4)
    left_in, right_in, gap_w_in = 0.55, 0.1, 0.25
    top_in, bottom_in, gap_h_in = 0.75, 0.95, 0.45
    width_in = left_in + cols * axes_w_in + (cols - 1) * gap_w_in + right_in
    height_in = top_in + rows * axes_h_in + (rows - 1) * gap_h_in + bottom_in
    fig = _new_figure(width_in, height_in)
    fig.subplots_adjust(
        left=left_in / width_in,
        right=1.0 - right_in / width_in,
        top=1.0 - top_in / height_in,
        bottom=bottom_in / height_in,
        wspace=gap_w_in / axes_w_in,
        hspace=gap_h_in / axes_h_in,
    )
    floorplan = FloorPlan.from_scenario(scenario)  # one map for every panel
    object_places = initial_object_places(scenario)
    fov_rad = math.radians(scenario.camera.fov_deg)
    diagonal_m = math.hypot(room.width_m, room.height_m)
    scale = min(1.5, max(0.5, diagonal_m / _REFERENCE_DIAGONAL_M))
    axes = fig.subplots(rows, cols, sharex=True, sharey=True, squeeze=False).ravel()
    scans_seen: set[str] = set()
    for ax, scheme in zip(axes, schemes, strict=False):
        rec = first[scheme]
        view = views.get(scheme, TraceView((), ()))
        scans_seen |= {s.kind for s in view.scans}
        draw_map(
            ax,
            scenario,
            floorplan=floorplan,
            object_places=object_places,
            show_access_poses=False,
            legend=False,
        )
        _draw_trajectory(ax, rec, view, fov_rad, scale)
        ax.xaxis.set_major_locator(MultipleLocator(4.0))
        ax.yaxis.set_major_locator(MultipleLocator(2.0))
        m = rec.metrics
        observed = " + ".join(f"{n} {k}" for k, n in sorted(m.observations.items()))
        ax.set_title(
            f"{scheme}: path {m.path_length_m:.1f} m, time {m.total_time_s:.0f} s"
            + (f"; {observed}" if observed else "; no observation"),
            color=_colour(scheme),
            y=TITLE_Y,
            fontweight="bold",
            fontsize=10,
        )
        ax.label_outer()
    for ax in axes[len(schemes) :]:
        ax.set_visible(False)
    seeds = sorted({first[s].metrics.seed for s in schemes})
    fig.suptitle(
        f"Robot trajectories (seed {', '.join(map(str, seeds))}); objects at their true places "
        "at the start",
        fontsize=11.5,
        y=1.0 - 0.12 / height_in,
        va="top",
    )
    fig.legend(
        handles=_trajectory_legend(scans_seen, scenario),
        loc="lower center",
        ncol=9,
        fontsize=8.5,
        frameon=False,
        bbox_to_anchor=(0.5, 0.0),
    )
    return fig


# --- path and time ------------------------------------------------------------------------------


def path_time_figure(records: Sequence[RunRecord]) -> Figure:
    """Mean path length and time per scheme with one-sd error bars, and the ratio to the oracle."""
    by: dict[str, list[RunRecord]] = {}
    for rec in records:
        by.setdefault(rec.metrics.scheme, []).append(rec)
    schemes = _ordered(list(by))
    counts = sorted({len(by[s]) for s in schemes})
    runs_text = f"{counts[0]} runs" if len(counts) == 1 else f"{counts[0]}-{counts[-1]} runs"
    fig = _new_figure(10.0, 4.2)
    fig.subplots_adjust(left=0.075, right=0.99, top=0.88, bottom=0.1, wspace=0.22)
    for k, (what, unit, attr) in enumerate(
        (("Path length", "m", "path_length_m"), ("Time", "s", "total_time_s"))
    ):
        ax = fig.add_subplot(1, 2, k + 1)
        means: list[float] = []
        sds: list[float] = []
        for scheme in schemes:
            values = [float(getattr(r.metrics, attr)) for r in by[scheme]]
            means.append(statistics.fmean(values))
            sds.append(statistics.stdev(values) if len(values) > 1 else 0.0)
        oracle = means[schemes.index("oracle")] if "oracle" in schemes else None
        bars = ax.bar(
            schemes, means, yerr=sds, capsize=6, color=[_colour(s) for s in schemes], width=0.65
        )
        for bar, mean, sd in zip(bars, means, sds, strict=True):
            text = f"{mean:.1f}"
            if oracle:
                text += f"\n×{mean / oracle:.2f} oracle"
            ax.annotate(
                text,
                (bar.get_x() + bar.get_width() / 2, mean + sd),
                ha="center",
                va="bottom",
                xytext=(0, 3),
                textcoords="offset points",
                fontsize=8.5,
            )
        ax.set_ylim(0, max(m + s for m, s in zip(means, sds, strict=True)) * 1.22)
        ax.set_ylabel(f"{what} ({unit})")
        ax.set_title(f"{what}, mean ± sd", fontsize=10.5, y=TITLE_Y)
        ax.spines[["top", "right"]].set_visible(False)
    fig.suptitle(f"Path length and time per scheme ({runs_text} each)", fontsize=11)
    return fig


def ablation_figure(records: Sequence[RunRecord]) -> Figure:
    """One row per scheme spec, in the order run: mean time and path over the oracle's mean.

    Variants are coloured as the scheme they vary, so a reader sees at once which knob moves
    active toward the baselines and whether a baseline given active's planning closes the gap.
    """
    by: dict[str, list[RunRecord]] = {}
    for rec in records:
        by.setdefault(rec.metrics.scheme, []).append(rec)
    bases = _ordered(list(dict.fromkeys(s.partition(":")[0] for s in by)))
    specs = sorted(by, key=lambda s: (bases.index(s.partition(":")[0]), ":" in s, s))
    if "oracle" not in by:
        raise ActiveObsError("the ablation figure needs oracle runs to divide by")
    fig = _new_figure(10.0, 0.42 * len(specs) + 1.3)
    fig.subplots_adjust(left=0.36, right=0.97, top=1 - 0.6 / fig.get_figheight(), bottom=0.12)
    rows = np.arange(len(specs))[::-1]
    for k, (what, attr) in enumerate((("time", "total_time_s"), ("path", "path_length_m"))):
        ax = fig.add_subplot(1, 2, k + 1)
        oracle = statistics.fmean(float(getattr(r.metrics, attr)) for r in by["oracle"])
        ratios = [
            statistics.fmean(float(getattr(r.metrics, attr)) for r in by[s]) / oracle for s in specs
        ]
        colours = [_colour(s.partition(":")[0]) for s in specs]
        ax.barh(rows, ratios, color=colours, height=0.66)
        for row, value in zip(rows, ratios, strict=True):
            ax.annotate(
                f"{value:.2f}",
                (value, row),
                xytext=(3, 0),
                textcoords="offset points",
                va="center",
                fontsize=8,
            )
        ax.axvline(1.0, color=END_COLOUR, linewidth=0.8, linestyle=":")
        ax.set_xlim(0, max(ratios) * 1.15)
        ax.set_yticks(rows, specs if k == 0 else [""] * len(specs), fontsize=8)
        ax.set_xlabel(f"mean {what} / the oracle's")
        ax.spines[["top", "right"]].set_visible(False)
    runs = sorted({len(v) for v in by.values()})
    fig.suptitle(f"Ablation: time and path over the oracle ({runs[0]} runs per row)", fontsize=11)
    return fig


# --- time per task step -------------------------------------------------------------------------


def _bar_polygons(
    x: npt.NDArray[np.int_],
    bottom: npt.NDArray[np.float64],
    height: npt.NDArray[np.float64],
    *,
    width: float,
) -> list[npt.NDArray[np.float64]]:
    half = width / 2.0
    return [
        np.array([(xi - half, b), (xi + half, b), (xi + half, b + h), (xi - half, b + h)])
        for xi, b, h in zip(x, bottom, height, strict=True)
        if h > 0.0
    ]


def step_times_figure(records: Sequence[RunRecord]) -> Figure:
    """Time per task step of each scheme's lowest-seed run, stacked verify / search / task."""
    first = first_runs(records)
    schemes = _ordered(list(first))
    panel_in = 3.0
    fig = _new_figure(11.0, panel_in * len(schemes) + 0.9)
    height_in = fig.get_figheight()
    fig.subplots_adjust(
        left=0.07, right=0.99, top=1.0 - 0.85 / height_in, bottom=1.05 / height_in, hspace=0.85
    )
    top = max(
        (s.task_s + s.verify_s + s.search_s for r in first.values() for s in r.metrics.steps),
        default=1.0,
    )
    axes = fig.subplots(len(schemes), 1, sharey=True, squeeze=False)[:, 0]
    for ax, scheme in zip(axes, schemes, strict=True):
        m = first[scheme].metrics
        x = np.arange(len(m.steps))
        verify = np.array([s.verify_s for s in m.steps])
        search = np.array([s.search_s for s in m.steps])
        task = np.array([s.task_s for s in m.steps])
        # Bottom to top in the order they ran: observations before or during the task behavior.
        # One collection per kind rather than one Rectangle artist per bar: much faster to draw.
        bottom = np.zeros(len(m.steps))
        for kind, heights in (("verify", verify), ("search", search), ("task", task)):
            ax.add_collection(
                PolyCollection(
                    _bar_polygons(x, bottom, heights, width=0.75),
                    facecolors=KIND_COLOURS[kind],
                    edgecolors="none",
                )
            )
            bottom = bottom + heights
        ax.set_xticks(x, [s.label for s in m.steps], rotation=28, ha="right", fontsize=7.5)
        ax.set_xlim(-0.6, max(len(m.steps), 1) - 0.4)
        ax.set_ylim(0, top * 1.08)
        ax.set_ylabel("time (s)")
        ax.set_title(
            f"{scheme}: total {m.total_time_s:.0f} s = task {m.task_time_s:.0f} + verify "
            f"{m.verify_time_s:.0f} + search {m.search_time_s:.0f} (seed {m.seed})",
            color=_colour(scheme),
            y=TITLE_Y,
            fontweight="bold",
            fontsize=10,
        )
        ax.spines[["top", "right"]].set_visible(False)
        ax.grid(axis="y", alpha=0.3)
        ax.set_axisbelow(True)
    fig.legend(
        handles=[
            Patch(color=KIND_COLOURS["task"], label="task behavior"),
            Patch(color=KIND_COLOURS["verify"], label="verify (pi_o)"),
            Patch(color=KIND_COLOURS["search"], label="search (pi_s)"),
        ],
        loc="upper center",
        ncol=3,
        fontsize=9,
        frameon=False,
        bbox_to_anchor=(0.5, 1.0),
        title="Time per task step; an observation counts for the step it served",
        title_fontsize=10,
    )
    return fig


# --- behavior timeline --------------------------------------------------------------------------


@dataclass
class _Bars:
    """Segments of one lane drawn alike: one collection per group keeps the artist count low."""

    running: list[tuple[float, float]] = field(default_factory=list)
    suspended: list[tuple[float, float]] = field(default_factory=list)
    failed: list[tuple[float, float]] = field(default_factory=list)
    cancelled: list[tuple[float, float]] = field(default_factory=list)
    cancelled_at_s: list[float] = field(default_factory=list)


def task_lanes_of(scenario: Scenario) -> list[str]:
    """The domain's task behaviors as timeline rows: its own order, navigations last (next to
    the observations that suspend them)."""
    specs = make_domain(scenario).task_specs
    return sorted(specs, key=lambda name: specs[name].is_navigation)


def timeline_lanes(
    views: Sequence[TraceView], task_order: Sequence[str] = ()
) -> tuple[list[str], list[str]]:
    """(task lanes, observation lanes): `task_order` and the paper's two observation kinds
    first, then any other behavior the traces show."""
    names = {(s.category, s.name) for view in views for s in view.behaviors}
    tasks = list(task_order) + sorted(n for c, n in names if c == "task" and n not in task_order)
    observations = list(OBSERVATION_LANES) + sorted(
        n for c, n in names if c != "task" and n not in OBSERVATION_LANES
    )
    return tasks, observations


def _lane_bars(view: TraceView, until_s: float) -> dict[tuple[str, str], _Bars]:
    lanes: dict[tuple[str, str], _Bars] = {}
    for span in view.behaviors:
        category = "task" if span.category == "task" else "observation"
        bars = lanes.setdefault((category, span.name), _Bars())
        running, suspended = span.segments(until_s)
        if span.outcome == "fail":
            bars.failed.extend(running)
        elif span.outcome in ("cancel", "withdraw"):
            bars.cancelled.extend(running)
            bars.cancelled_at_s.append(span.end_s if span.end_s is not None else until_s)
        else:
            bars.running.extend(running)
        bars.suspended.extend(suspended)
    return lanes


def _draw_lanes(
    ax: Axes, view: TraceView, until_s: float, rows: Mapping[tuple[str, str], int]
) -> tuple[int, int, int]:
    """Returns the numbers of suspensions, failures and cancellations drawn."""
    height = 0.74
    ends: list[tuple[float, int]] = []
    for (category, name), bars in _lane_bars(view, until_s).items():
        row = rows[(category, name)]
        colour = KIND_COLOURS["task"] if category == "task" else KIND_COLOURS.get(name, "#999999")
        y = (row - height / 2, height)
        if bars.running:
            ax.broken_barh(bars.running, y, facecolors=colour, edgecolors="none")
        if bars.suspended:
            ax.broken_barh(
                bars.suspended,
                y,
                facecolors="white",
                edgecolors=colour,
                hatch="////",
                linewidth=0.8,
            )
        if bars.failed:
            ax.broken_barh(
                bars.failed, y, facecolors=colour, edgecolors="black", hatch="xx", linewidth=0.8
            )
        if bars.cancelled:
            ax.broken_barh(
                bars.cancelled, y, facecolors=colour, edgecolors="black", alpha=0.55, linewidth=0.8
            )
        # The mark sits at the cancellation, which may come while the behavior is suspended.
        ends.extend((t_s, row) for t_s in bars.cancelled_at_s)
    if ends:
        ax.plot([t for t, _ in ends], [r for _, r in ends], ls="", marker="X", ms=8, color="black")
    suspensions = sum(len(s.suspensions) for s in view.behaviors)
    failures = sum(1 for s in view.behaviors if s.outcome == "fail")
    cancels = sum(1 for s in view.behaviors if s.outcome in ("cancel", "withdraw"))
    return suspensions, failures, cancels


def timeline_figure(
    records: Sequence[RunRecord],
    views: Mapping[str, TraceView],
    task_order: Sequence[str] = (),
) -> Figure:
    """A Gantt chart per scheme (its lowest-seed run): a hatched segment is a task behavior
    suspended while an observation has the robot. `task_order`: the task rows' order (see
    `task_lanes_of`)."""
    first = first_runs(records)
    schemes = _ordered(list(first))
    panel_in = 2.15
    fig = _new_figure(12.0, panel_in * len(schemes) + 1.1)
    height_in = fig.get_figheight()
    fig.subplots_adjust(
        left=0.085, right=0.985, top=1.0 - 0.75 / height_in, bottom=0.5 / height_in, hspace=0.42
    )
    end_s = max(r.metrics.total_time_s for r in first.values())
    task_lanes, observation_lanes = timeline_lanes(list(views.values()), task_order)
    labels = task_lanes + observation_lanes
    rows = {("task", n): i for i, n in enumerate(task_lanes)} | {
        ("observation", n): len(task_lanes) + i for i, n in enumerate(observation_lanes)
    }
    axes = fig.subplots(len(schemes), 1, sharex=True, squeeze=False)[:, 0]
    for ax, scheme in zip(axes, schemes, strict=True):
        m = first[scheme].metrics
        view = views.get(scheme, TraceView((), ()))
        suspensions, failures, cancels = _draw_lanes(ax, view, m.total_time_s, rows)
        # Task lanes above the line, observations below.
        ax.axhline(len(task_lanes) - 0.5, color="#bbbbbb", lw=0.8)
        ax.axvline(m.total_time_s, color=_colour(scheme), lw=1.2, ls="--")
        ax.set_yticks(range(len(labels)), labels, fontsize=8)
        ax.set_ylim(len(labels) - 0.45, -0.55)
        ax.xaxis.set_major_locator(MultipleLocator(50.0))
        ax.grid(axis="x", alpha=0.3)
        ax.set_axisbelow(True)
        ax.set_title(
            f"{scheme}: done at {m.total_time_s:.0f} s; {_count(suspensions, 'suspension')}, "
            f"{failures} failed, {cancels} cancelled (seed {m.seed})",
            color=_colour(scheme),
            y=TITLE_Y,
            fontweight="bold",
            fontsize=9.5,
            loc="left",
        )
    axes[0].set_xlim(0, end_s * 1.02)
    axes[-1].set_xlabel("virtual time (s)")
    fig.legend(
        handles=[
            Patch(color=KIND_COLOURS["task"], label="task behavior"),
            Patch(fc="white", ec=KIND_COLOURS["task"], hatch="////", label="suspended"),
            Patch(color=KIND_COLOURS["verify"], label="verify (pi_o)"),
            Patch(color=KIND_COLOURS["search"], label="search (pi_s)"),
            Patch(fc=KIND_COLOURS["task"], ec="black", hatch="xx", label="failed"),
            Line2D([], [], marker="X", ls="", color="black", ms=8, label="cancelled"),
            Line2D([], [], color="#555555", ls="--", label="run done"),
        ],
        loc="upper center",
        ncol=7,
        fontsize=8.5,
        frameon=False,
        bbox_to_anchor=(0.5, 1.0 - 0.05 / height_in),
        title="Behaviors over time",
        title_fontsize=10,
    )
    return fig


# --- saving -------------------------------------------------------------------------------------


def _check_formats(formats: Sequence[str]) -> None:
    unknown = [f for f in formats if f not in ALL_FORMATS]
    if unknown:
        raise ValueError(f"figure formats: expected some of {ALL_FORMATS}, got {unknown}")


def save_figure(
    fig: Figure, out_dir: Path, stem: str, formats: Sequence[str] = FORMATS
) -> list[Path]:
    """Write `fig` as <stem>.<format> for each format, each file atomically, and remove a
    <stem> file of another format left by an earlier call: it would show older results."""
    _check_formats(formats)
    written: list[Path] = []
    # Fixed SVG ids (same results, same bytes) and text kept as text (smaller, faster SVG).
    with rc_context({"svg.hashsalt": "activeobs", "svg.fonttype": "none"}):
        for fmt in formats:
            buffer = io.BytesIO()
            # No dates or software versions in the files: same results, same bytes.
            metadata: dict[str, Any] = {"Date": None} if fmt == "svg" else {"Software": None}
            # zlib's fastest level: half the encoding time of its default, files 4 % larger.
            extra: dict[str, Any] = {"pil_kwargs": {"compress_level": 1}} if fmt == "png" else {}
            fig.savefig(buffer, format=fmt, dpi=DPI, metadata=metadata, **extra)
            written.append(write_bytes_atomic(out_dir / f"{stem}.{fmt}", buffer.getvalue()))
    for fmt in ALL_FORMATS:
        if fmt not in formats:
            (out_dir / f"{stem}.{fmt}").unlink(missing_ok=True)
    return written


@dataclass(frozen=True)
class _FigureInputs:
    """What every figure of an experiment is drawn from, read once (and sent to workers)."""

    records: list[RunRecord]
    plain: list[RunRecord]  # runs of schemes without options
    scenario: Scenario
    views: dict[str, TraceView]
    lanes: list[str]


def _build_figure(stem: str, inputs: _FigureInputs) -> Figure:
    if stem == "trajectories":
        return trajectories_figure(inputs.plain, inputs.scenario, inputs.views)
    if stem == "ablation":
        return ablation_figure(inputs.records)
    if stem == "path_time":
        return path_time_figure(inputs.records)
    if stem == "step_times":
        return step_times_figure(inputs.plain)
    if stem == "timeline":
        return timeline_figure(inputs.plain, inputs.views, inputs.lanes)
    raise ValueError(f"no figure named {stem!r}")


def _make_one(
    stem: str, inputs: _FigureInputs, figures_dir: Path, formats: Sequence[str]
) -> list[Path]:
    return save_figure(_build_figure(stem, inputs), figures_dir, stem, formats)


def _init_figure_worker(parent_pid: int) -> None:
    from activeobs.experiments.experiment import die_with_parent

    die_with_parent(parent_pid)


def make_figures(out_dir: Path, *, formats: Sequence[str] = FORMATS, jobs: int = 1) -> list[Path]:
    """Remake every figure of an experiment folder into `out_dir/figures/`, with up to `jobs`
    processes (one figure each at a time; the files are the same for any `jobs`)."""
    _check_formats(formats)
    records = load_records(out_dir)
    if not records:
        raise ActiveObsError(f"{out_dir}: no finished runs to plot")
    scenario_file = out_dir / "scenario.yaml"
    if not scenario_file.is_file():
        raise ActiveObsError(f"{scenario_file}: missing; it is written by the experiment")
    scenario = load_scenario(scenario_file)
    # An ablation (scheme specs with options) gets its own figure; the per-run figures show the
    # schemes as registered, which stay readable side by side.
    plain = [r for r in records if ":" not in r.metrics.scheme]
    ablation = len(plain) < len(records)
    first = first_runs(plain)
    views = {
        scheme: read_trace_view(trace_path(out_dir, RunKey(scheme, rec.metrics.seed)))
        for scheme, rec in first.items()
    }
    inputs = _FigureInputs(records, plain, scenario, views, task_lanes_of(scenario))
    figures_dir = out_dir / "figures"
    # The costliest first, so that two workers finish together.
    stems = ["trajectories", "step_times", "timeline", "ablation" if ablation else "path_time"]
    if jobs <= 1:
        return [path for stem in stems for path in _make_one(stem, inputs, figures_dir, formats)]
    # Forked workers (the platform default on Linux) inherit matplotlib already imported.
    with ProcessPoolExecutor(
        max_workers=min(jobs, len(stems)),
        initializer=_init_figure_worker,
        initargs=(os.getpid(),),
    ) as pool:
        made = list(
            pool.map(_make_one, stems, repeat(inputs), repeat(figures_dir), repeat(formats))
        )
    return [path for paths in made for path in paths]
