"""The objects an instruction may name: by name or by color, case-insensitive; and their places.

A place is named by its object's name and its own, joined by a dot: ``tray.slot1`` (it has no
color). ``resolve`` finds an object, ``reference`` an object or a place.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from instructo.errors import ValidationError
from instructo.geometry import Vector3
from instructo.kg.records import PLACE_SEPARATOR, ObjectRecord, reference_parts


@dataclass(frozen=True)
class Reference:
    """What an instruction names: an object, or one of its places (``place`` not None)."""

    obj: ObjectRecord
    place: str | None = None

    @property
    def name(self) -> str:
        """How the task records it: "puck_red" or "tray.slot1"."""
        return self.obj.name if self.place is None else f"{self.obj.name}{PLACE_SEPARATOR}{self.place}"

    @property
    def point(self) -> Vector3 | None:
        """The place's point in the object's frame O (m); None for an object."""
        return None if self.place is None else self.obj.place(self.place)


class ObjectCatalog:
    """The objects an instruction may name, by name or by color, and their places."""

    def __init__(self, objects: Iterable[ObjectRecord]) -> None:
        self.objects = {o.name: o for o in objects}

    def resolve(self, given: Any, what: str = "object") -> ObjectRecord:
        """The object named (or, if only one has it, colored) ``given``; a place is refused here."""
        if not isinstance(given, str) or not given.strip():
            raise ValidationError(
                f"{what} must be an object's name or color as a string, got {given!r}; known: {self.describe()}"
            )
        key = given.strip().lower()
        if key in self.objects:
            return self.objects[key]
        by_name = [o for name, o in self.objects.items() if name.lower() == key]
        if by_name:
            return by_name[0]
        by_color = [o for o in self.objects.values() if o.color.lower() == key]
        if len(by_color) == 1:
            return by_color[0]
        if len(by_color) > 1:
            names = ", ".join(sorted(o.name for o in by_color))
            raise ValidationError(f"{len(by_color)} objects are {given}: {names}; name one of them")
        if PLACE_SEPARATOR in key:
            self.reference(given, what)  # an unknown place says so, naming the object's places
            raise ValidationError(f"{given.strip()!r} is a place; {what} must be an object: {self.describe()}")
        raise ValidationError(f"unknown {what} {given!r}; known: {self.describe()}")

    def reference(self, given: Any, what: str = "object or place") -> Reference:
        """The object (by name or color) or the place ("tray.slot1", by name) ``given`` names."""
        if not isinstance(given, str) or PLACE_SEPARATOR not in given:
            return Reference(self.resolve(given, what))
        obj_name, place = reference_parts(given.strip())
        obj = next((o for name, o in self.objects.items() if name.lower() == obj_name.lower()), None)
        if obj is None:
            raise ValidationError(
                f"unknown object {obj_name!r} in the place {given.strip()!r}; objects with places: {self.with_places()}"
            )
        found = next((name for name in obj.place_names if name.lower() == (place or "").lower()), None)
        if found is None:
            known = f"{obj.name}'s places: {', '.join(obj.place_names)}" if obj.places else f"{obj.name} has no places"
            raise ValidationError(f"unknown place {given.strip()!r}; {known}")
        return Reference(obj, found)

    def places(self) -> list[str]:
        """Every place, qualified: ``["tray.slot1", ...]``, in the objects' and the places' order."""
        return [f"{o.name}{PLACE_SEPARATOR}{place}" for o in self.objects.values() for place in o.place_names]

    def with_places(self) -> str:
        return ", ".join(o.name for o in self.objects.values() if o.places) or "none"

    def describe(self) -> str:
        return (
            ", ".join(name if o.color == name else f"{name} ({o.color})" for name, o in sorted(self.objects.items()))
            or "none"
        )
