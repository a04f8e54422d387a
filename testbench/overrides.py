"""Apply a TOML override table to a (nested) frozen dataclass with ``dataclasses.replace``."""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

T = TypeVar("T")


class OverrideError(ValueError):
    """An override names an unknown field or gives a value of the wrong type.

    ``key`` is the dotted path of the offending entry relative to the override table.
    """

    def __init__(self, key: str, expectation: str) -> None:
        super().__init__(f"{key}: {expectation}")
        self.key = key
        self.expectation = expectation


def apply_overrides(config: T, table: dict[str, Any], prefix: str = "") -> T:
    """``config`` with the fields in ``table`` replaced; sub-tables recurse into nested
    dataclasses. Integers are accepted where a float is expected; nothing else is coerced."""
    if not dataclasses.is_dataclass(config) or isinstance(config, type):
        raise TypeError(f"expected a dataclass instance, got {type(config).__name__}")
    names = {f.name for f in dataclasses.fields(config)}
    changes: dict[str, Any] = {}
    for key, value in table.items():
        where = f"{prefix}{key}"
        if key not in names:
            raise OverrideError(
                where, f"unknown key; expected one of {', '.join(sorted(names))}"
            )
        current = getattr(config, key)
        if dataclasses.is_dataclass(current):
            if not isinstance(value, dict):
                raise OverrideError(where, "expected a table")
            changes[key] = apply_overrides(current, value, f"{where}.")
        else:
            changes[key] = _checked(current, value, where)
    return dataclasses.replace(config, **changes)  # type: ignore[type-var]


def _checked(current: object, value: object, where: str) -> object:
    """``value`` if it has the type of ``current`` (int -> float widening allowed)."""
    if isinstance(current, bool) or isinstance(value, bool):
        if isinstance(current, bool) and isinstance(value, bool):
            return value
        raise OverrideError(where, f"expected {type(current).__name__}, got {value!r}")
    if isinstance(current, float) and isinstance(value, int | float):
        return float(value)
    if isinstance(current, tuple) and isinstance(value, list):
        return tuple(_checked(current[0], v, f"{where}[{i}]") if current else v
                     for i, v in enumerate(value))
    if isinstance(value, type(current)):
        return value
    raise OverrideError(where, f"expected {type(current).__name__}, got {value!r}")
