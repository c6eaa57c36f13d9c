"""The reference data the reports quote, and the rule that turns a slope table into limits.

* :func:`paper_tables` - the seed paper's Tables 1-4, section 5.1 and the a_w values of section
  5.2's text, as printed (``assets/eval/paper_tables.toml``), each with its source string;
* :func:`jtg_limits` - the JTG D20 maximum grade per design speed
  (``assets/roads/jtg_d20.toml`` through :class:`~truckgym.envs.roads.design.DesignLimits`);
* :func:`comfort_scale` - the ISO 2631-1 Annex C reactions and their onsets
  (``assets/metrics/iso2631_evaluation.toml``);
* :class:`SlopeRule` and :func:`max_slope` - the derivation of a maximum slope per speed from a
  table of outcomes and comfort values (the rule is stated in words by :meth:`SlopeRule.text`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

from truckgym.assets import load_toml

PAPER_ASSET = "eval/paper_tables.toml"
JTG_ASSET = "roads/jtg_d20.toml"
COMFORT_ASSET = "metrics/iso2631_evaluation.toml"


# ----------------------------------------------------------------------------- paper
@functools.cache
def paper_tables() -> dict:
    """The seed paper's tables as printed (a dict of the TOML tables; each has ``source``)."""
    doc = load_toml(PAPER_ASSET)
    for name in ("table1", "table2", "table2_text", "table3", "table4", "section5_1"):
        if name not in doc or not doc[name].get("source"):
            raise ValueError(f"{PAPER_ASSET}: [{name}] is missing or has no source")
    t2 = doc["table2"]
    if len(t2["cells"]) != len(t2["slope_pct"]) or any(
        len(row) != len(t2["speed_kmh"]) for row in t2["cells"]
    ):
        raise ValueError(f"{PAPER_ASSET}: [table2] cells do not match slope_pct x speed_kmh")
    return doc


def source_note(table: str) -> str:
    """``"<source> (assets/eval/paper_tables.toml [table])"`` for a report."""
    return f"{paper_tables()[table]['source']} (`assets/{PAPER_ASSET}` [{table}])"


def paper_table2_cell(slope_pct: float, speed_kmh: float):
    """The paper's Table 2 entry: ``"ok"``, ``"fail"``, an a_w [m/s^2], or ``None`` (not in the
    table)."""
    t2 = paper_tables()["table2"]
    try:
        i = [float(s) for s in t2["slope_pct"]].index(float(slope_pct))
        j = [float(v) for v in t2["speed_kmh"]].index(float(speed_kmh))
    except ValueError:
        return None
    return t2["cells"][i][j]


def paper_table2_text(slope_pct: float, speed_kmh: float) -> float | None:
    """An a_w [m/s^2] quoted in section 5.2's text for this cell, else ``None``."""
    t = paper_tables()["table2_text"]
    for s, v, a in zip(t["slope_pct"], t["speed_kmh"], t["a_w"], strict=True):
        if float(s) == float(slope_pct) and float(v) == float(speed_kmh):
            return float(a)
    return None


# ----------------------------------------------------------------------------- JTG
@dataclass(frozen=True)
class JTGRow:
    design_speed: float  # [km/h]
    max_grade_pct: float  # [%]


@functools.cache
def jtg_limits() -> tuple[tuple[JTGRow, ...], str]:
    """JTG D20 maximum grade per tabulated design speed, fastest first, and the source."""
    from truckgym.envs.roads.design import DesignLimits

    doc = load_toml(JTG_ASSET)
    rows = tuple(
        JTGRow(float(v), round(100.0 * DesignLimits.for_speed(float(v)).max_grade, 6))
        for v in doc["design_speed"]["value"]
    )
    return rows, str(doc["max_grade"]["source"])


def jtg_source_note() -> str:
    return f"{jtg_limits()[1]} (`assets/{JTG_ASSET}` [max_grade])"


# ----------------------------------------------------------------------------- comfort
@functools.cache
def comfort_scale() -> tuple[tuple[str, float], ...]:
    """ISO 2631-1 Annex C reactions with the a_v [m/s^2] at which each begins (truckgym's
    lower-bound rule, docs/metrics.md)."""
    scale = load_toml(COMFORT_ASSET)["comfort_scale"]
    return tuple((str(k), float(x)) for k, x in zip(scale["labels"], scale["lower"], strict=True))


def comfort_threshold(limit) -> tuple[float, str]:
    """``(threshold [m/s^2], description)`` for ``limit``: a reaction name of the ISO 2631-1
    scale (the threshold is its onset: a_v must stay below it) or a number [m/s^2]."""
    names = dict(comfort_scale())
    if isinstance(limit, str) and limit in names:
        x = names[limit]
        if x <= 0.0:
            raise ValueError(
                f"comfort_limit {limit!r} begins at 0 m/s^2: no value is below it; "
                f"choose one of {list(names)[1:]}"
            )
        return x, f"the onset of '{limit}' in ISO 2631-1 Annex C ({x:g} m/s^2)"
    try:
        x = float(limit)
    except (TypeError, ValueError):
        raise ValueError(
            f"comfort_limit must be one of {list(names)[1:]} or a number of m/s^2, got {limit!r}"
        ) from None
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(f"comfort_limit must be a finite a_v > 0 m/s^2, got {limit!r}")
    return x, f"{x:g} m/s^2"


# ----------------------------------------------------------------------------- the rule
@dataclass(frozen=True)
class MaxSlope:
    """A derived maximum slope [%]: ``value`` with ``bound`` ``"="`` (the steepest allowed grid
    slope below a refused one), ``">="`` (the grid's steepest slope was allowed: the limit may
    be higher) or ``"<"`` (not even the gentlest grid slope, ``value``, was allowed)."""

    value: float
    bound: str

    def __post_init__(self) -> None:
        if self.bound not in ("=", ">=", "<"):
            raise ValueError(f"MaxSlope.bound must be '=', '>=' or '<', got {self.bound!r}")

    def text(self) -> str:
        v = f"{self.value:g}"
        return v if self.bound == "=" else f"≥ {v}" if self.bound == ">=" else f"< {v}"

    def minus(self, other: float) -> str:
        """This limit minus ``other`` [%] in percentage points, keeping the bound."""
        d = self.value - float(other)
        s = f"{d:+g}"
        return s if self.bound == "=" else f"≥ {s}" if self.bound == ">=" else f"< {s}"

    def minus_limit(self, other: MaxSlope) -> str:
        """This limit minus another derived limit [pp], with what the bounds allow (``?``
        where they leave the sign of the difference open)."""
        d = f"{self.value - other.value:+g}"
        lower = {"=": "=", ">=": ">=", "<": "<"}[self.bound]
        if other.bound == "=":
            return self.minus(other.value)
        # other.value is a lower (>=) or strict upper (<) bound of the other limit
        flip = {
            "=": "≤" if other.bound == ">=" else ">",
            ">=": "?" if other.bound == ">=" else ">",
            "<": "<" if other.bound == ">=" else "?",
        }[lower]
        return "?" if flip == "?" else f"{flip} {d}"


def max_slope(slopes: Sequence[float], allowed: Sequence[bool]) -> MaxSlope:
    """The steepest slope of the grid such that it and every gentler grid slope are allowed."""
    if len(slopes) != len(allowed) or not slopes:
        raise ValueError("slopes and allowed must be non-empty and of the same length")
    order = sorted(range(len(slopes)), key=lambda i: slopes[i])
    best = None
    for i in order:
        if not allowed[i]:
            break
        best = slopes[i]
    if best is None:
        return MaxSlope(float(slopes[order[0]]), "<")
    if best == slopes[order[-1]]:
        return MaxSlope(float(best), ">=")
    return MaxSlope(float(best), "=")


@dataclass(frozen=True)
class SlopeRule:
    """A cell is *allowed* when the run completes (every seed) and the seat a_v stays below
    ``comfort_limit`` [m/s^2]; the maximum slope per speed is then :func:`max_slope`."""

    comfort_limit: float  # [m/s^2]
    comfort_text: str

    def __post_init__(self) -> None:
        if not (math.isfinite(self.comfort_limit) and self.comfort_limit > 0.0):
            raise ValueError(
                f"SlopeRule.comfort_limit must be a finite a_v > 0 m/s^2, "
                f"got {self.comfort_limit!r}"
            )

    @classmethod
    def named(cls, limit) -> SlopeRule:
        return cls(*comfort_threshold(limit))

    def allowed(self, completed: bool, a_v: float | None) -> bool:
        return bool(completed) and a_v is not None and a_v < self.comfort_limit

    def allowed_paper(self, cell) -> bool:
        """The rule on a Table 2 entry of the paper: a check mark (no discomfort) counts as
        a_v below 0.315 m/s^2, a cross as a failed run."""
        if cell == "fail":
            return False
        if cell == "ok":
            return self.comfort_limit >= comfort_threshold("a little uncomfortable")[0]
        return float(cell) < self.comfort_limit

    def text(self) -> str:
        return (
            "the maximum slope at a speed is the steepest slope of the grid at which the run "
            "at that constant speed completes the road (for every seed) and the seat a_v "
            f"(cell mean) stays below {self.comfort_text}, provided every gentler slope of the "
            "grid is allowed too"
        )


__all__ = [
    "JTGRow",
    "MaxSlope",
    "SlopeRule",
    "comfort_scale",
    "comfort_threshold",
    "jtg_limits",
    "jtg_source_note",
    "max_slope",
    "paper_table2_cell",
    "paper_table2_text",
    "paper_tables",
    "source_note",
]
