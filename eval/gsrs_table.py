"""GSRS's weight-specific speed table: for each weight class, from the design vehicle down in
5,000 lb steps, the highest whole speed whose T_f + T_e stays at or below the limit, with the
temperatures and the descent time at that speed (the program's "Max Weight, Max Speed, T_Desc,
T_Emerg, T_Final, Time" output), as Markdown rounded like the program and as CSV. The model it
is built on is :mod:`truckgym.eval.gsrs_model`; how the program chooses and lists the rows is in
:mod:`truckgym.eval.gsrs`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from truckgym.eval import report as rp
from truckgym.eval.gsrs_model import (
    MAX_SPEED_RANGE,
    TEMPERATURE_RANGE,
    GsrsConstants,
    chain_heat,
    check_segments,
    check_weight,
    checked_or_default,
    default_constants,
    start_temperatures,
)

COLUMNS = ("weight_lb", "max_speed_mph", "t_descent_f", "t_emergency_f", "t_final_f", "time_min")
HEADERS = (
    "weight [lb]",
    "max speed [mph]",
    "T_desc [F]",
    "T_emerg [F]",
    "T_final [F]",
    "time [min]",
)


# ----------------------------------------------------------------------------- the table
@dataclass(frozen=True)
class GsrsRow:
    """One weight class: its highest safe whole speed and the temperatures at that speed."""

    weight_lb: float  # [lb]
    max_speed_mph: int  # [mph], 0 when no speed 1..V_max is safe
    t_descent_f: float | None  # [F] T_f at the bottom (None without a safe speed)
    t_emergency_f: float | None  # [F] T_e
    t_final_f: float | None  # [F] T_f + T_e
    time_min: float | None  # [min] descent time at that speed

    def as_dict(self) -> dict:
        return {k: getattr(self, k) for k in COLUMNS}


@dataclass(frozen=True)
class GsrsTable:
    """GSRS's weight-specific speed table (its "Max Weight, Max Speed, T_Desc, T_Emerg, T_Final,
    Time" output) and the inputs that made it."""

    rows: tuple[GsrsRow, ...]
    segments: tuple[tuple[float, float], ...]  # ((grade [-], length [mi]), ...)
    limit_f: float  # [F]
    t0_f: float  # [F]
    ambient_f: float  # [F]
    max_speed_mph: int  # [mph]

    @property
    def total_length_mi(self) -> float:
        return sum(length for _, length in self.segments)  # [mi]

    def speed(self, weight_lb: float) -> int:
        """The table's speed [mph] for a listed weight class [lb]."""
        for r in self.rows:
            if r.weight_lb == weight_lb:
                return r.max_speed_mph
        raise ValueError(
            f"weight_lb must be one of {[r.weight_lb for r in self.rows]}, got {weight_lb!r}"
        )

    def caption(self) -> str:
        profile = ", ".join(f"{100 * g:g} % x {length:g} mi" for g, length in self.segments)
        return (
            f"GSRS weight-specific speeds: {profile}; limit {self.limit_f:g} F on T_f + T_e; "
            f"T_0 {self.t0_f:g} F; ambient {self.ambient_f:g} F; speeds 1-"
            f"{self.max_speed_mph} mph"
        )

    def to_markdown(self) -> str:
        """The caption and the table, rounded to whole numbers as the program prints them."""

        def whole(x):
            return "-" if x is None else f"{round(x):d}"

        body = rp.md_table(
            HEADERS,
            [
                (
                    f"{r.weight_lb:g}",
                    r.max_speed_mph,
                    whole(r.t_descent_f),
                    whole(r.t_emergency_f),
                    whole(r.t_final_f),
                    whole(r.time_min),
                )
                for r in self.rows
            ],
        )
        return f"{self.caption()}\n\n{body}\n"

    def to_csv(self, path) -> Path:
        """The rows, unrounded, as CSV with :data:`COLUMNS`; returns the path."""
        return rp.write_csv(Path(path), [r.as_dict() for r in self.rows], COLUMNS)


def _weights(max_weight: float, min_weight: float | None, step: float) -> list[float]:
    out, j = [], 0
    while (w := max_weight - j * step) > 0.0 and (min_weight is None or w >= min_weight):
        out.append(w)  # [lb]
        j += 1
    return out


def weight_specific_speeds(
    segments,
    max_weight_lb: float | None = None,
    limit_f: float | None = None,
    min_weight_lb: float | None = None,
    t0_f: float | None = None,
    ambient_f: float | None = None,
    max_speed_mph: int | None = None,
    constants: GsrsConstants | None = None,
) -> GsrsTable:
    """GSRS's table for a profile: weight classes from ``max_weight_lb`` [lb] (default 80,000)
    down in 5,000 lb steps, each with the highest whole speed in 1..``max_speed_mph`` [mph]
    (default 65) whose T_f + T_e stays at or below ``limit_f`` [F] (default 500).

    ``min_weight_lb`` None lists classes as the program's filter does: down to the first one
    whose speed reaches ``max_speed_mph`` (or the last class above 0 lb); a weight [lb] in
    (0, max_weight_lb] lists every class down to it.
    """
    c = default_constants() if constants is None else constants
    segs = check_segments(segments)
    w_max = check_weight(c.max_weight if max_weight_lb is None else max_weight_lb, "max_weight_lb")
    w_min = checked_or_default("min_weight_lb", min_weight_lb, None, 0.0, w_max, lo_open=True)
    t0, ambient = start_temperatures(t0_f, ambient_f, c)
    t_hi = TEMPERATURE_RANGE[1]  # [F]
    limit = checked_or_default("limit_f", limit_f, c.temperature_limit, ambient, t_hi, lo_open=True)
    v_top = c.max_speed if max_speed_mph is None else max_speed_mph
    lo, hi = MAX_SPEED_RANGE
    try:
        whole_speed = float(v_top).is_integer() and lo <= v_top <= hi
    except (TypeError, ValueError):
        whole_speed = False
    if not whole_speed:
        raise ValueError(
            f"max_speed_mph must be a whole number in [{lo}, {hi}] mph, got {max_speed_mph!r}"
        )
    v_top = int(v_top)
    total = sum(length for _, length in segs)  # [mi]
    rows = []
    for w in _weights(w_max, w_min, c.weight_step):
        best = None  # (V [mph], T_f [F], T_e [F])
        for v in range(1, v_top + 1):
            t_f = chain_heat(segs, float(v), w, t0, ambient, c)  # [F]
            t_e = c.emergency_coefficient * w * v**2  # [F]
            if t_f + t_e <= limit:
                best = (v, t_f, t_e)
        if best is None:
            rows.append(GsrsRow(w, 0, None, None, None, None))
        else:
            v, t_f, t_e = best
            rows.append(GsrsRow(w, v, t_f, t_e, t_f + t_e, total * 60.0 / v))
        if w_min is None and rows[-1].max_speed_mph == v_top:
            break
    return GsrsTable(tuple(rows), segs, limit, t0, ambient, v_top)


def weight_specific_speed(downgrade: float, length: float, mass: float) -> float:
    """[km/h] GSRS's weight-specific speed for one constant ``downgrade`` [-] of ``length`` [m]
    at the vehicle mass ``mass`` [kg]: the highest whole mph whose T_f + T_e stays within the
    limit (0 if no speed is safe)."""
    from truckgym.eval.gsrs_model import LB, MILE

    w = mass / LB  # [lb]
    t = weight_specific_speeds([(downgrade, length / MILE)], max_weight_lb=w, min_weight_lb=w)
    return t.rows[0].max_speed_mph * (MILE / 1000.0)  # [km/h per mph]


__all__ = [
    "COLUMNS",
    "HEADERS",
    "GsrsRow",
    "GsrsTable",
    "weight_specific_speed",
    "weight_specific_speeds",
]
