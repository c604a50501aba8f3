"""The benchmark's figure, remade from its result files alone.

Three panels, one row of schemes each: time and path over the oracle's on the same layout (one
dot per layout where both runs succeeded, the box the quartiles, the black bar the mean with its
95 % interval), and the outcome of every run as a stacked bar. Built on a bare Figure (no pyplot
state), saved with `activeobs.viz.figures.save_figure` (same results, same bytes).
"""

from __future__ import annotations

import statistics
import zlib
from collections.abc import Sequence
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Patch, Rectangle
from matplotlib.ticker import MaxNLocator, NullLocator

from activeobs.experiments.benchmark import (
    REFERENCE_SCHEME,
    BenchmarkRecord,
    MeanInterval,
    per_layout_ratios,
)
from activeobs.runtime.outcome import Outcome
from activeobs.viz.figures import FORMATS, SCHEME_COLOURS, SCHEME_ORDER, save_figure

OUTCOME_COLOURS = {
    Outcome.SUCCEEDED: "#4daf4a",
    Outcome.FAILED: "#ff7f00",
    Outcome.STALLED: "#984ea3",
    Outcome.CAPPED: "#a6a6d9",
    Outcome.CRASHED: "#e41a1c",
}


_RATIO_TICKS = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0)


def _ordered(schemes: Sequence[str]) -> list[str]:
    known = [s for s in SCHEME_ORDER if s in schemes]
    return known + sorted(s for s in schemes if s not in SCHEME_ORDER)


def _jitter(seed: int, scheme: str) -> float:
    """A fixed horizontal offset per dot in [-0.18, 0.18]: dots apart, same figure every time."""
    return (zlib.crc32(f"{scheme}-{seed}".encode()) % 1000 / 999.0 - 0.5) * 0.36


def _box(ax: Axes, values: Sequence[float], y: float, colour: str) -> None:
    """Quartiles as a box, the median as a coloured line, whiskers to the extremes (drawn by
    hand: `boxplot`'s orientation argument changed name between matplotlib versions)."""
    if len(values) >= 2:
        q1, median, q3 = statistics.quantiles(values, n=4, method="inclusive")
    else:
        q1 = median = q3 = values[0]
    ax.plot([min(values), q1], [y, y], color="#777777", lw=0.9, zorder=2)
    ax.plot([q3, max(values)], [y, y], color="#777777", lw=0.9, zorder=2)
    ax.add_patch(
        Rectangle((q1, y - 0.22), q3 - q1, 0.44, fill=False, edgecolor="#777777", zorder=2)
    )
    ax.plot([median, median], [y - 0.22, y + 0.22], color=colour, lw=1.6, zorder=2)


def _ratio_panel(
    ax: Axes, records: Sequence[BenchmarkRecord], schemes: Sequence[str], what: str
) -> None:
    ax.axvline(1.0, color="#888888", lw=0.9, ls="--", zorder=1)
    for row, scheme in enumerate(schemes):
        ratios = per_layout_ratios(records, scheme, what)
        y = len(schemes) - 1 - row
        colour = SCHEME_COLOURS.get(scheme, "#e7298a")
        if not ratios:
            ax.text(1.0, y, "  no layout where both succeeded", va="center", fontsize=8)
            continue
        values = list(ratios.values())
        _box(ax, values, y, colour)
        ax.scatter(
            values,
            [y + _jitter(seed, scheme) for seed in ratios],
            s=12,
            color=colour,
            alpha=0.75,
            edgecolors="none",
            zorder=3,
        )
        interval = MeanInterval.of(values)
        assert interval is not None
        if interval.low is not None and interval.high is not None:
            ax.plot([interval.low, interval.high], [y + 0.36, y + 0.36], color="black", lw=2.2)
        ax.plot([interval.mean], [y + 0.36], marker="|", color="black", ms=9, mew=2)
        # Above the mean, where the data are dense, not past the longest whisker.
        ax.annotate(
            f"mean {interval.mean:.2f} (n={interval.n})",
            (interval.high if interval.high is not None else interval.mean, y + 0.36),
            xytext=(5, 0),
            textcoords="offset points",
            va="center",
            fontsize=8,
        )
    # Ratios are skewed (a few layouts cost several times the oracle's): a log axis keeps the
    # bulk near 1 readable.
    ax.set_xscale("log")
    ticks = [t for t in _RATIO_TICKS if ax.get_xlim()[0] <= t <= ax.get_xlim()[1]]
    ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_yticks(range(len(schemes)), list(reversed(schemes)))
    ax.set_ylim(-0.7, len(schemes) - 0.3)
    label = "Time" if what == "time" else "Path length"
    ax.set_xlabel(f"{label} / the oracle's on the same layout")
    ax.set_title(f"{label} relative to the oracle", fontsize=10.5)
    ax.spines[["top", "right"]].set_visible(False)


def _outcome_panel(
    ax: Axes, records: Sequence[BenchmarkRecord], schemes: Sequence[str], height_in: float
) -> None:
    for row, scheme in enumerate(schemes):
        y = len(schemes) - 1 - row
        mine = [r for r in records if r.metrics.scheme == scheme]
        left = 0
        for outcome, colour in OUTCOME_COLOURS.items():
            count = sum(r.outcome is outcome for r in mine)
            if count == 0:
                continue
            ax.barh(y, count, left=left, color=colour, height=0.6, edgecolor="white", lw=0.6)
            ax.text(left + count / 2.0, y, str(count), ha="center", va="center", fontsize=8)
            left += count
    ax.set_yticks(range(len(schemes)), list(reversed(schemes)))
    ax.set_ylim(-0.7, len(schemes) - 0.3)
    ax.set_xlabel("runs")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_title("Outcome of every run", fontsize=10.5)
    ax.spines[["top", "right"]].set_visible(False)
    handles = [Patch(color=c, label=o.value) for o, c in OUTCOME_COLOURS.items()]
    # Under the panel, in the figure's bottom margin (set in inches by benchmark_figure).
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.5 / height_in - 0.12),
        ncol=3,
        fontsize=8,
        frameon=False,
    )


def benchmark_figure(records: Sequence[BenchmarkRecord], *, title: str = "") -> Figure:
    schemes = _ordered(list(dict.fromkeys(r.metrics.scheme for r in records)))
    compared = [s for s in schemes if s != REFERENCE_SCHEME] or schemes
    layouts = len({r.layout_seed for r in records})
    height_in = 2.2 + 0.6 * len(schemes)
    fig = Figure(figsize=(14.0, height_in))
    FigureCanvasAgg(fig)
    # Fixed margins in inches, whatever the number of schemes: title above, legend below.
    fig.subplots_adjust(
        left=0.09, right=0.985, top=1.0 - 0.75 / height_in, bottom=1.4 / height_in, wspace=0.4
    )
    _ratio_panel(fig.add_subplot(1, 3, 1), records, compared, "time")
    _ratio_panel(fig.add_subplot(1, 3, 2), records, compared, "path")
    _outcome_panel(fig.add_subplot(1, 3, 3), records, schemes, height_in)
    heading = title or f"Randomized benchmark: {layouts} layouts"
    fig.suptitle(
        f"{heading}. Dots: one layout where the scheme and the oracle both succeeded; "
        "box: quartiles; black bar: mean and 95 % interval",
        fontsize=10.5,
    )
    return fig


def save_benchmark_figure(
    records: Sequence[BenchmarkRecord],
    out_dir: Path,
    *,
    title: str = "",
    formats: Sequence[str] = FORMATS,
) -> list[Path]:
    """Write figures/benchmark.<format> under `out_dir`."""
    fig = benchmark_figure(records, title=title)
    return save_figure(fig, out_dir / "figures", "benchmark", formats)
