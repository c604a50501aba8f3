"""Where every object truly is: a marker slot on a place, with the robot, or handed over."""

from __future__ import annotations

from collections.abc import Sequence

from activeobs.scenario.schema import WorldObject
from activeobs.world.floorplan import XY, FloorPlan, slot_fill_order


class ObjectLedger:
    """The true state of the objects (and people). Mutated only by the simulator."""

    def __init__(
        self, floorplan: FloorPlan, objects: Sequence[WorldObject], capacity: int = 1
    ) -> None:
        self._floorplan = floorplan
        self.capacity = capacity  # how many objects the robot carries at once
        self.names = tuple(o.name for o in objects)
        self.marker_ids = {o.name: o.marker_id for o in objects}
        self._where: dict[str, tuple[str, int] | None] = {}
        self._occupant: dict[tuple[str, int], str] = {}
        self._held: list[str] = []  # in the order picked
        self._handed: dict[str, str] = {}  # object -> the person it was handed to
        for obj in objects:
            slot = self.free_slot(obj.at)
            if slot is None:  # validation refuses an overfull place
                raise ValueError(f"{obj.name}: {obj.at} has no free slot left")
            self._set(obj.name, obj.at, slot)

    def _set(self, obj: str, place: str, slot: int) -> None:
        self._where[obj] = (place, slot)
        self._occupant[(place, slot)] = obj

    def _clear(self, obj: str) -> None:
        spot = self._where.get(obj)
        if spot is not None:
            del self._occupant[spot]
        self._where[obj] = None

    @property
    def held(self) -> tuple[str, ...]:
        """What the robot carries, in the order it picked them."""
        return tuple(self._held)

    @property
    def full_handed(self) -> bool:
        """The robot carries all it can."""
        return len(self._held) >= self.capacity

    def place_of(self, obj: str) -> str | None:
        """The place it is at; None while the robot holds it or after it was handed over."""
        spot = self._where[obj]
        return None if spot is None else spot[0]

    def slot_of(self, obj: str) -> int | None:
        spot = self._where[obj]
        return None if spot is None else spot[1]

    def slot_xy(self, obj: str) -> XY | None:
        spot = self._where[obj]
        if spot is None:
            return None
        return self._floorplan.place(spot[0]).marker_slots[spot[1]]

    def free_slot(self, place: str) -> int | None:
        """The preferred free slot of `place`, or None if it is full."""
        for slot in slot_fill_order(len(self._floorplan.place(place).marker_slots)):
            if (place, slot) not in self._occupant:
                return slot
        return None

    def move(self, obj: str, to_place: str) -> int:
        """Move an object lying on some place onto `to_place`; returns the slot it took."""
        if self._where[obj] is None:
            raise ValueError(f"{obj} is not on a place")
        slot = self.free_slot(to_place)
        if slot is None:
            raise ValueError(f"{to_place} has no free slot")
        self._clear(obj)
        self._set(obj, to_place, slot)
        return slot

    def pick(self, obj: str) -> None:
        if self.full_handed:
            raise ValueError(f"the robot already carries {', '.join(self._held)}")
        if self._where[obj] is None:
            raise ValueError(f"{obj} is not on any place")
        self._clear(obj)
        self._held.append(obj)

    def which_held(self, obj: str | None) -> str | None:
        """The carried object a put or hand-over of `obj` means: `obj` if carried; with no
        name, the only object carried. None if there is no such object."""
        if obj is None:
            return self._held[0] if len(self._held) == 1 else None
        return obj if obj in self._held else None

    def put(self, obj: str, place: str) -> int:
        """Put a carried object on `place`; returns the slot it took."""
        if obj not in self._held:
            raise ValueError(f"the robot does not carry {obj}")
        slot = self.free_slot(place)
        if slot is None:
            raise ValueError(f"{place} has no free slot")
        self._set(obj, place, slot)
        self._held.remove(obj)
        return slot

    def hand_over(self, obj: str, recipient: str) -> None:
        """Give a carried object to a person; it leaves the world of places."""
        if obj not in self._held:
            raise ValueError(f"the robot does not carry {obj}")
        self._held.remove(obj)
        self._handed[obj] = recipient

    def handed_to(self, obj: str) -> str | None:
        return self._handed.get(obj)

    def snapshot(self) -> dict[str, str | None]:
        """Object -> place (None when held or handed over), in scenario order."""
        return {obj: self.place_of(obj) for obj in self.names}
