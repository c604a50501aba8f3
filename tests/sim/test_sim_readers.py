from __future__ import annotations

from collections.abc import Callable

from activeobs.scenario import Scenario
from activeobs.sim import LibrarySim


def test_scripted_moves_take_a_free_slot_and_skips_are_logged(
    library_scenario: Scenario, make_variant: Callable[..., Scenario]
) -> None:
    events = [
        {"t_s": 5.0, "book": "book_1", "from": "shelf_1", "to": "shelf_3"},
        {"t_s": 6.0, "book": "book_1", "from": "shelf_1", "to": "shelf_4"},  # no longer there
    ]
    sim = LibrarySim(make_variant(library_scenario, readers={"events": events}))
    sim.advance(10.0)
    records = [r for r in sim.event_log() if r["event"].startswith("reader_")]
    assert [r["event"] for r in records] == ["reader_move", "reader_skip"]
    assert records[0]["slot"] == 1  # book_3 holds the middle slot (2); next in fill order
    assert records[1]["reason"] == "book_1 is on shelf_3, not on shelf_1"
    assert sim.ground_truth.book_places()["book_1"] == "shelf_3"


def test_default_scenario_moves_books_before_the_run(sim: LibrarySim) -> None:
    assert sim.ground_truth.book_places() == {
        "book_1": "shelf_1",
        "book_2": "shelf_3",
        "book_3": "shelf_6",
    }


def test_stochastic_readers_use_their_places_and_stop(
    library_scenario: Scenario, make_variant: Callable[..., Scenario]
) -> None:
    readers = {
        "events": [],
        "stochastic": {"rate_per_s": 0.2, "places": ["shelf_4", "shelf_5"], "until_s": 300.0},
    }
    sim = LibrarySim(make_variant(library_scenario, readers=readers))
    sim.advance(1000.0)
    records = [r for r in sim.event_log() if r["event"].startswith("reader_")]
    moves = [r for r in records if r["event"] == "reader_move"]
    assert 20 < len(records) < 100  # about 60 expected
    assert all(r["t_s"] <= 300.0 for r in records)
    assert all(r["to"] in ("shelf_4", "shelf_5") and r["to"] != r["from"] for r in moves)
    assert sim.next_event_s() is None
    # Books on one place never share a slot.
    slots: dict[str, tuple[str, int]] = {}
    for r in moves:
        slots[r["book"]] = (r["to"], r["slot"])
    assert len(set(slots.values())) == len(slots)
