"""Where every book truly is: a marker slot on a place, or the robot's gripper."""

from __future__ import annotations

from collections.abc import Sequence

from activeobs.scenario.schema import Book
from activeobs.world.floorplan import XY, FloorPlan, slot_fill_order


class BookLedger:
    """The true state of the books. Mutated only by the simulator."""

    def __init__(self, floorplan: FloorPlan, books: Sequence[Book]) -> None:
        self._floorplan = floorplan
        self.book_names = tuple(b.name for b in books)
        self.marker_ids = {b.name: b.marker_id for b in books}
        self._where: dict[str, tuple[str, int] | None] = {}
        self._occupant: dict[tuple[str, int], str] = {}
        self._holding: str | None = None
        for book in books:
            slot = self.free_slot(book.place)
            if slot is None:
                raise ValueError(f"{book.name}: {book.place} has no free marker slot left")
            self._set(book.name, book.place, slot)

    def _set(self, book: str, place: str, slot: int) -> None:
        self._where[book] = (place, slot)
        self._occupant[(place, slot)] = book

    def _clear(self, book: str) -> None:
        spot = self._where.get(book)
        if spot is not None:
            del self._occupant[spot]
        self._where[book] = None

    @property
    def holding(self) -> str | None:
        return self._holding

    def place_of(self, book: str) -> str | None:
        """The place the book is on; None while the robot holds it."""
        spot = self._where[book]
        return None if spot is None else spot[0]

    def slot_of(self, book: str) -> int | None:
        spot = self._where[book]
        return None if spot is None else spot[1]

    def slot_xy(self, book: str) -> XY | None:
        spot = self._where[book]
        if spot is None:
            return None
        return self._floorplan.place(spot[0]).marker_slots[spot[1]]

    def free_slot(self, place: str) -> int | None:
        """The preferred free slot of `place`, or None if it is full."""
        for slot in slot_fill_order(len(self._floorplan.place(place).marker_slots)):
            if (place, slot) not in self._occupant:
                return slot
        return None

    def move(self, book: str, to_place: str) -> int:
        """Move a book lying on some place onto `to_place`; returns the slot it took."""
        if self._where[book] is None:
            raise ValueError(f"{book} is held by the robot")
        slot = self.free_slot(to_place)
        if slot is None:
            raise ValueError(f"{to_place} has no free slot")
        self._clear(book)
        self._set(book, to_place, slot)
        return slot

    def pick(self, book: str) -> None:
        if self._holding is not None:
            raise ValueError(f"the robot already holds {self._holding}")
        if self._where[book] is None:
            raise ValueError(f"{book} is not on any place")
        self._clear(book)
        self._holding = book

    def put(self, place: str) -> int:
        """Put the held book on `place`; returns the slot it took."""
        book = self._holding
        if book is None:
            raise ValueError("the robot holds no book")
        slot = self.free_slot(place)
        if slot is None:
            raise ValueError(f"{place} has no free slot")
        self._set(book, place, slot)
        self._holding = None
        return slot

    def snapshot(self) -> dict[str, str | None]:
        """Book -> place (None when held), in scenario order."""
        return {book: self.place_of(book) for book in self.book_names}
