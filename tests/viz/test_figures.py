"""The experiment's figures: what they read from the results, what they draw, the files."""

from __future__ import annotations

import itertools
import math
import shutil
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.collections import PolyCollection
from matplotlib.colors import to_rgb
from matplotlib.text import Annotation

from activeobs.experiments.experiment import RunRecord, load_records, run_experiment
from activeobs.scenario import Scenario, load_scenario
from activeobs.scenario.loader import resolve_scenario_path
from activeobs.scenario.schema import Movers
from activeobs.sim import WorldSim
from activeobs.viz.figures import (
    ALL_FORMATS,
    KIND_COLOURS,
    BehaviorSpan,
    TraceView,
    direction_arrows,
    first_runs,
    initial_object_places,
    make_figures,
    read_trace_view,
    task_lanes_of,
    timeline_figure,
    timeline_lanes,
    trajectories_figure,
)
from activeobs.world.floorplan import FloorPlan

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
SCHEMES = ("active", "reactive", "accompanying", "oracle")
STEMS = ("trajectories", "path_time", "step_times", "timeline")


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return load_scenario(SCENARIOS / "missing_book.yaml")


@pytest.fixture(scope="module")
def experiment(tmp_path_factory: pytest.TempPathFactory, scenario: Scenario) -> Path:
    out = tmp_path_factory.mktemp("experiment")
    run_experiment(scenario, SCHEMES, runs=2, out_dir=out)
    return out


@pytest.fixture(scope="module")
def records(experiment: Path) -> list[RunRecord]:
    return load_records(experiment)


@pytest.fixture(scope="module")
def views(experiment: Path, records: list[RunRecord]) -> dict[str, TraceView]:
    return {
        scheme: read_trace_view(experiment / "traces" / f"{scheme}-{rec.metrics.seed}.jsonl")
        for scheme, rec in first_runs(records).items()
    }


# --- inputs ---------------------------------------------------------------------------------------


def test_initial_places_apply_the_moves_at_t0(library_scenario: Scenario) -> None:
    assert initial_object_places(library_scenario) == {
        "book_1": "shelf_1",
        "book_2": "shelf_3",
        "book_3": "shelf_6",
    }


_SHELVES = st.sampled_from(["shelf_a", "shelf_b", "shelf_c"])


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.sampled_from([0.0, 0.0, 5.0]),
            st.sampled_from(["book_1", "book_2"]),
            _SHELVES,
            _SHELVES,
        ),
        max_size=6,
    )
)
def test_initial_places_are_the_simulators_at_t0(
    scenario: Scenario, moves: list[tuple[float, str, str, str]]
) -> None:
    """Whatever the reader events (chains, stale `from` places, later moves), the figures put
    the books where the simulator has them when the run starts."""
    events = [{"t_s": t, "object": b, "from": f, "to": to} for t, b, f, to in moves]
    changed = scenario.model_copy(update={"movers": Movers.model_validate({"events": events})})
    sim = WorldSim(changed)
    sim.reset()
    assert initial_object_places(changed) == sim.ground_truth.object_places()


def test_trace_view_reads_suspensions_scans_and_outcomes(views: dict[str, TraceView]) -> None:
    active = views["active"]
    # missing_book, active: the verify and both searches run while goto_shelf is suspended.
    suspended = [s for s in active.behaviors if s.suspensions]
    assert suspended and all(s.name == "goto_shelf" for s in suspended)
    assert any(s.outcome == "cancel" for s in active.behaviors)
    assert {s.kind for s in active.scans} == {"verify", "search"}
    assert all(s.places for s in active.scans)
    reactive = views["reactive"]
    assert [s.args for s in reactive.behaviors if s.outcome == "fail"] == [("book_1", "shelf_a")]
    assert {s.kind for s in reactive.scans} == {"search"}
    assert views["oracle"].scans == ()


_times = st.floats(min_value=0.0, max_value=500.0, allow_nan=False)


@settings(max_examples=80, deadline=None)
@given(_times, st.lists(st.tuples(_times, _times), max_size=5), st.one_of(st.none(), _times))
def test_span_segments_cover_the_behavior_once(
    start_s: float, pauses: list[tuple[float, float]], length_s: float | None
) -> None:
    """Running and suspended segments never overlap and together cover start..end exactly."""
    cursor = start_s
    suspensions: list[tuple[float, float | None]] = []
    for gap_s, pause_s in pauses:
        suspensions.append((cursor + gap_s, cursor + gap_s + pause_s))
        cursor += gap_s + pause_s
    end_s = None if length_s is None else cursor + length_s
    span = BehaviorSpan("b", "task", "goto_shelf", (), start_s, end_s, "end", suspensions)
    until_s = cursor + 10.0
    running, suspended = span.segments(until_s)
    pieces = sorted(running + suspended)
    stop_s = end_s if end_s is not None else until_s
    assert sum(w for _, w in pieces) == pytest.approx(stop_s - start_s)
    for (a, wa), (b, _) in itertools.pairwise(pieces):
        assert a + wa <= b + 1e-9
    assert all(w > 0.0 for _, w in pieces)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(min_value=0.5, max_value=30.0),
    st.floats(min_value=-math.pi, max_value=math.pi),
    st.floats(min_value=0.5, max_value=4.0),
)
def test_arrows_point_along_the_path(length_m: float, heading_rad: float, spacing_m: float) -> None:
    direction = np.array([math.cos(heading_rad), math.sin(heading_rad)])
    # A straight path with a repeated point (the robot turning on the spot) in the middle.
    xy = np.array([[1.0, 2.0], [1.0, 2.0] + direction * length_m / 2, [1.0, 2.0]])
    xy[2] = xy[1]
    xy = np.vstack((xy, [1.0, 2.0] + direction * length_m))
    arrows = direction_arrows(xy, spacing_m=spacing_m)
    assert len(arrows) == math.ceil(length_m / spacing_m - 0.5)
    for tip, left, right in arrows:
        assert np.all(np.isfinite([tip, left, right]))
        base = (left + right) / 2.0
        assert np.dot(tip - base, direction) > 0.0  # pointing forwards
        along = tip - base
        assert abs(direction[0] * along[1] - direction[1] * along[0]) < 1e-9  # along the path


# --- what the figures draw ------------------------------------------------------------------------


def test_trajectories_show_books_at_their_places_at_t0(
    scenario: Scenario, records: list[RunRecord], views: dict[str, TraceView]
) -> None:
    fig = trajectories_figure(records, scenario, views)
    floorplan = FloorPlan.from_scenario(scenario)
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == len(SCHEMES)

    def slot_place(xy: tuple[float, float]) -> str:
        return next(
            p.name
            for p in floorplan.places.values()
            if any(math.dist(xy, slot) < 1e-9 for slot in p.marker_slots)
        )

    for ax in panels:
        labels = {a.get_text(): a.xy for a in ax.texts if isinstance(a, Annotation)}
        # book_1 was moved from shelf_a to shelf_c at t = 0: it is drawn on shelf_c.
        assert slot_place(labels["book 1"]) == "shelf_c"
        assert slot_place(labels["book 2"]) == "shelf_b"


def test_trajectory_titles_and_scan_markers(
    scenario: Scenario, records: list[RunRecord], views: dict[str, TraceView]
) -> None:
    fig = trajectories_figure(records, scenario, views)
    first = first_runs(records)
    panels = {ax.get_title().split(":")[0]: ax for ax in fig.axes if ax.get_visible()}
    assert sorted(panels) == sorted(SCHEMES)
    for scheme, ax in panels.items():
        m = first[scheme].metrics
        assert f"path {m.path_length_m:.1f} m, time {m.total_time_s:.0f} s" in ax.get_title()
        # The view sectors: one polygon per scan, in the colour of the agent that asked for it.
        sectors: dict[str, int] = {}
        for collection in ax.collections:
            if isinstance(collection, PolyCollection) and collection.get_zorder() == 8:
                face = np.asarray(collection.get_facecolor())[0, :3]
                kind = next(k for k, c in KIND_COLOURS.items() if np.allclose(face, to_rgb(c)))
                sectors[kind] = len(collection.get_paths())
        assert sectors == dict(Counter(scan.kind for scan in views[scheme].scans)), scheme


def test_timeline_hatches_suspensions_and_failures(
    records: list[RunRecord], views: dict[str, TraceView]
) -> None:
    fig = timeline_figure(records, views)
    panels = {ax.get_title(loc="left").split(":")[0]: ax for ax in fig.axes}
    hatches = {
        scheme: {c.get_hatch() for c in ax.collections if c.get_hatch()}
        for scheme, ax in panels.items()
    }
    assert "////" in hatches["active"]  # goto_shelf suspended while observing
    assert "xx" not in hatches["active"]
    assert "xx" in hatches["reactive"]  # the failed fetch
    assert hatches["oracle"] == set()
    assert "1 cancelled" in panels["active"].get_title(loc="left")


@pytest.mark.parametrize(
    ("name", "lanes"),
    [
        ("library", ["fetch", "place", "goto_shelf", "goto_table"]),
        ("hospital", ["take", "give", "goto_cabinet", "goto_room"]),
    ],
)
def test_timeline_rows_are_the_domains_behaviors_navigations_last(
    name: str, lanes: list[str]
) -> None:
    assert task_lanes_of(load_scenario(resolve_scenario_path(name))) == lanes
    # A behavior no domain declares still gets a row, after the declared ones.
    extra = BehaviorSpan("b1", "task", "wave", (), 0.0, 1.0, "end")
    tasks, observations = timeline_lanes([TraceView((extra,), ())], lanes)
    assert tasks == [*lanes, "wave"] and observations == ["verify", "search"]


# --- files ----------------------------------------------------------------------------------------


def test_make_figures_writes_png_by_default(experiment: Path) -> None:
    written = make_figures(experiment)
    assert sorted(p.name for p in written) == sorted(f"{stem}.png" for stem in STEMS)


def test_make_figures_in_two_processes_writes_the_same_files(
    experiment: Path, tmp_path: Path
) -> None:
    serial = {p.name: p.read_bytes() for p in make_figures(experiment, formats=ALL_FORMATS)}
    copy = tmp_path / "copy"
    shutil.copytree(experiment, copy)
    shutil.rmtree(copy / "figures")
    parallel = make_figures(copy, formats=ALL_FORMATS, jobs=2)
    assert [p.parent for p in parallel] == [copy / "figures"] * len(serial)
    assert {p.name: p.read_bytes() for p in parallel} == serial


def test_make_figures_refuses_an_unknown_format(experiment: Path) -> None:
    with pytest.raises(ValueError, match="expected some of"):
        make_figures(experiment, formats=("png", "jpeg"))


def test_make_figures_writes_png_and_svg_reproducibly(experiment: Path) -> None:
    written = make_figures(experiment, formats=("png", "svg"))
    assert sorted(p.name for p in written) == sorted(
        f"{stem}.{fmt}" for stem in STEMS for fmt in ("png", "svg")
    )
    first = {p.name: p.read_bytes() for p in written}
    assert all(first[f"{s}.png"].startswith(b"\x89PNG\r\n\x1a\n") for s in STEMS)
    assert all(b"<svg" in first[f"{s}.svg"][:1000] for s in STEMS)
    assert sorted(p.name for p in (experiment / "figures").iterdir()) == sorted(first)
    # Agg PNGs are reproducible by construction; SVG ids are only with a fixed hash salt.
    again = make_figures(experiment, formats=("svg",))
    assert {p.name: p.read_bytes() for p in again} == {
        name: data for name, data in first.items() if name.endswith(".svg")
    }
