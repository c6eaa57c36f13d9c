"""Parameter sets as data: frozen dataclasses whose fields carry units, filled from TOML assets.

An asset file holds one table per field::

    [params.mu_cx]
    value = 0.62
    unit = "-"
    source = "where the number comes from"

:func:`from_asset` checks that every field is present, that the unit in the file equals the unit
the code declares for the field (so a file in the wrong units fails loudly) and that the file has
no unknown fields; the dataclass's own ``__post_init__`` then checks the ranges.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

from truckgym.assets import load_toml

T = TypeVar("T")


def unit(symbol: str, doc: str = "") -> dict[str, Any]:
    """Dataclass field metadata: ``field(metadata=unit("1/m", "bristle stiffness"))``."""
    return {"unit": symbol, "doc": doc}


def field_units(cls) -> dict[str, str]:
    """Units declared on the dataclass fields."""
    return {f.name: f.metadata.get("unit", "-") for f in dataclasses.fields(cls)}


def from_asset(cls: type[T], relative_path: str, table: str = "params", **overrides: Any) -> T:
    """Build ``cls`` from ``[table.<field>]`` entries of a packaged TOML file."""
    doc = load_toml(relative_path)
    try:
        entries = doc[table]
    except KeyError as exc:
        raise ValueError(f"{relative_path}: no [{table}] table") from exc
    return from_table(cls, entries, relative_path, table, **overrides)


def from_table(
    cls: type[T], entries: dict, where: str, table: str = "params", **overrides: Any
) -> T:
    """Build ``cls`` from a parsed ``{field: {value, unit, source}}`` table read from ``where``
    (a packaged asset or a user's file; named in the errors). ``overrides`` are plain values."""
    units = field_units(cls)
    unknown = sorted(set(entries) - set(units))
    if unknown:
        raise ValueError(f"{where}: unknown fields {unknown} for {cls.__name__}")
    kwargs: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if f.name in overrides:
            continue
        if f.name not in entries:
            has_default = (
                f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
            )
            if has_default:
                continue
            raise ValueError(f"{where}: [{table}.{f.name}] is missing")
        entry = entries[f.name]
        if not isinstance(entry, dict) or "value" not in entry:
            raise ValueError(f"{where}: [{table}.{f.name}] needs a 'value'")
        if "unit" not in entry:
            raise ValueError(
                f"{where}: [{table}.{f.name}] has no 'unit' (expected {units[f.name]!r})"
            )
        file_unit = entry["unit"]
        if file_unit != units[f.name]:
            raise ValueError(
                f"{where}: {f.name} is given in {file_unit!r} but {cls.__name__} "
                f"expects {units[f.name]!r}"
            )
        if not entry.get("source"):
            raise ValueError(f"{where}: [{table}.{f.name}] has no 'source'")
        kwargs[f.name] = entry["value"]
    kwargs.update(overrides)
    return cls(**kwargs)


def check_fields_finite(obj) -> None:
    """Every float field of a dataclass instance must be finite (``__post_init__`` helper)."""
    import math

    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and not math.isfinite(v):
            raise ValueError(f"{type(obj).__name__}.{f.name} must be finite, got {v!r}")


def check_positive(obj, *names: str) -> None:
    """``__post_init__`` helper: each named field must be > 0 (``None`` fields are skipped)."""
    for name in names:
        v = getattr(obj, name)
        if v is not None and not v > 0.0:
            raise ValueError(f"{type(obj).__name__}.{name} must be > 0, got {v!r}")


def check_nonnegative(obj, *names: str) -> None:
    """``__post_init__`` helper: each named field must be >= 0."""
    for name in names:
        v = getattr(obj, name)
        if not v >= 0.0:
            raise ValueError(f"{type(obj).__name__}.{name} must be >= 0, got {v!r}")
