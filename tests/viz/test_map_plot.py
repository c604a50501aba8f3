from __future__ import annotations

from pathlib import Path

import pytest
from matplotlib.figure import Figure

from activeobs.robot.skills import NavigateGoal, SkillState
from activeobs.scenario import Scenario
from activeobs.sim import WorldSim
from activeobs.viz.map_plot import draw_map, render_map


def test_render_png_atomically(library_scenario: Scenario, tmp_path: Path) -> None:
    out = render_map(library_scenario, tmp_path / "maps" / "library.png", title="t")
    assert out == tmp_path / "maps" / "library.png"
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in out.parent.iterdir()] == ["library.png"]  # no temp file left


def test_svg_is_reproducible(library_scenario: Scenario, tmp_path: Path) -> None:
    sim = WorldSim(library_scenario)
    goal_id = sim.send_goal(NavigateGoal(place="table_4"))
    while sim.state(goal_id) is SkillState.ACTIVE:
        next_s = sim.next_event_s()
        assert next_s is not None
        sim.advance(next_s)
    trajectory = sim.ground_truth.trajectory()
    books = sim.ground_truth.object_places()
    a = render_map(library_scenario, tmp_path / "a.svg", trajectory=trajectory, object_places=books)
    b = render_map(library_scenario, tmp_path / "b.svg", trajectory=trajectory, object_places=books)
    assert a.read_bytes() == b.read_bytes()
    assert b"<svg" in a.read_bytes() and b"trajectory" in a.read_bytes()


def test_draw_map_labels_every_place(library_scenario: Scenario) -> None:
    ax = Figure().add_subplot()
    draw_map(ax, library_scenario)
    texts = {t.get_text() for t in ax.texts}
    for item in library_scenario.world.places:
        assert item.name.replace("_", " ") in texts
    assert ax.get_aspect() == 1.0


def test_unsupported_image_type(library_scenario: Scenario, tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="unsupported image type"):
        render_map(library_scenario, tmp_path / "map.jpg")
