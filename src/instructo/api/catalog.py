"""The objects an instruction may name: by name or by color, case-insensitive."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from instructo.errors import ValidationError
from instructo.kg.records import ObjectRecord


class ObjectCatalog:
    """The objects an instruction may name, by name or by color."""

    def __init__(self, objects: Iterable[ObjectRecord]) -> None:
        self.objects = {o.name: o for o in objects}

    def resolve(self, given: Any, what: str = "object") -> ObjectRecord:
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
        raise ValidationError(f"unknown {what} {given!r}; known: {self.describe()}")

    def describe(self) -> str:
        return (
            ", ".join(name if o.color == name else f"{name} ({o.color})" for name, o in sorted(self.objects.items()))
            or "none"
        )
