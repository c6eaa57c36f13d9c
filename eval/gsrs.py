"""GSRS, the peer model: the FHWA Grade Severity Rating System's brake-temperature model and its
weight-specific safe descent speeds, computed the way the Wyoming DOT's GSRS program does.

Sources: Johnson, DiMarco & Allen, FHWA-RD-81-185 (1982), the model; the GSRS user manual
FHWA-IP-88-015; the Wyoming DOT's GSRS program (public source, GitHub Vincemikes294/GSRS-Latest,
``frmGSRS.vb``, ``butCompute_Click``), the routine followed here; the transcription in
``shared/reference/reference-data.md`` ("Downhill brake heating"). The constants are data:
``assets/eval/gsrs.toml`` (:class:`GsrsConstants`). US units throughout (F, hp, mph, mi, lb).

Per segment of grade theta (a fraction, positive downhill) and length L [mi] at speed V [mph]:

* K1 = 1.5 (1.1852 + 0.0331 V) [1/h], K2 = 1 / (0.1602 + 0.0078 V) [F/hp]
* F_drag = 459.35 + 0.132 V^2 [lb]; HP_b = (W theta - F_drag) V / 375 - 63.3 [hp]
* T_f = T_0 + (T_inf - T_0 + K2 HP_b) (1 - exp(-K1 L / V)) [F], T_0 the temperature at the top
  of the segment (150 F at the top of the grade), T_inf the ambient (90 F).

Segments are chained (each T_f is the next T_0). At the bottom an emergency stop adds
T_e = 3.11e-7 W V^2 [F]; a speed is safe when T_f + T_e <= the limit (500 F or 530 F). For each
weight class, W_max down in 5,000 lb steps, the program tries every whole speed 1..V_max.

What the program does, followed here (the model functions check their inputs but do not
change them):

* **No clamp on HP_b.** When the engine brake and drag exceed the grade force (light trucks,
  gentle grades, low speeds, upgrades), HP_b < 0 and T_f falls towards T_inf + K2 HP_b, below
  the ambient and even below 0 F (-218 F at 1 mph in the worked case). The program uses HP_b as
  it is (both ``frmGSRS.vb`` and ``frmMain.vb``), so we do too; it makes such speeds "safe".
* **Upgrades** (theta < 0) enter the same formula and cool the brakes the same way.
  ``frmGSRS.vb`` accepts any grade below 1; the later ``frmMain.vb`` rejects negative grades.
* **The speed chosen.** ``frmGSRS.vb`` marks a speed unsafe when T_f + T_e > limit (an equal
  value is safe) and its filter keeps the safe row with the highest T_f + T_e; ``frmMain.vb``
  keeps the highest speed with round(T_f + T_e) < limit. With T_f + T_e rising with speed (the
  cases GSRS is for) both give the highest safe speed, which is what we report (0 when none).
* **The rows listed.** Both filters stop after the first weight class whose speed reaches
  V_max (lighter ones would too): the default here (``min_weight_lb=None``); a number lists
  every class down to it. The program's weight loop runs to W_max - 5000 round(W_max/5000),
  i.e. to 0 lb or below; we stop at the last class above 0 lb.
* **Time** = total length x 60 / speed [min] (the program prints it rounded, CInt).
  The Markdown table rounds like the program's output (round half to even, as VB's CInt).
* V_max has no default in the program (an input); ours is 65 mph (the asset says why).

Worked value (reference-data.md): 80,000 lb, 6 %, 5 mi, 30 mph, T_0 150 F, 90 F ambient:
K1 = 3.2673 1/h, K2 = 2.5368 F/hp, F_drag = 578.15 lb, HP_b = 274.448 hp, so T_f = 417.1 F and
T_e = 22.4 F (the quoted 417 F and 22 F, rounded); T_f + T_e = 439.5 F.

**Difference from the brakes.py variant.** ``truckgym.envs.vehicle.brakes`` has
``gsrs_bottom_temperature`` / ``gsrs_safe_descent_speed``, "the GSRS thermal model with our road
loads", with the older constants of ``assets/vehicle/brakes.toml`` ``[gsrs]``: K1 = 1.1852 +
0.0331 V without the factor 1.5 (slower heating towards the same asymptote), a 73 hp engine
brake instead of 63.3 hp, and HP_b from *our* truck's road loads (its aerodynamic drag and
rolling resistance 0.015 at its mass) instead of F_drag = 459.35 + 0.132 V^2; a single segment,
no emergency-stop term (the 260 C limit is on T_f alone), SI inputs and outputs (m/s, C) and a
continuous speed grid. It isolates GSRS's thermal model for a comparison with our drum model;
this module is GSRS itself, for the peer comparison. With K1 alone reverted (no 1.5) the
worked case gives 343.7 F instead of 417.1 F.
"""

from __future__ import annotations

import argparse
import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from truckgym.envs.params import check_fields_finite, check_positive, from_asset, unit
from truckgym.envs.validation import scalar_in_range
from truckgym.eval import report as rp

log = logging.getLogger(__name__)

ASSET = "eval/gsrs.toml"
COLUMNS = ("weight_lb", "max_speed_mph", "t_descent_f", "t_emergency_f", "t_final_f", "time_min")
HEADERS = (
    "weight [lb]",
    "max speed [mph]",
    "T_desc [F]",
    "T_emerg [F]",
    "T_final [F]",
    "time [min]",
)
MAX_SPEED_RANGE = (1, 150)  # [mph] whole speeds a table may try
LENGTH_MAX = 1000.0  # [mi] longest segment accepted
WEIGHT_MAX = 1.0e6  # [lb] heaviest vehicle accepted
TEMPERATURE_RANGE = (-100.0, 2000.0)  # [F] brake and ambient temperatures accepted


# ----------------------------------------------------------------------------- constants
@dataclass(frozen=True)
class GsrsConstants:
    """The GSRS program's constants (``assets/eval/gsrs.toml``), in its US units."""

    k1_factor: float = field(metadata=unit("-", "K1 = factor (a + b V)"))
    k1_intercept: float = field(metadata=unit("1/h", "a"))
    k1_slope: float = field(metadata=unit("1/(h mph)", "b"))
    k2_intercept: float = field(metadata=unit("hp/degF", "1/K2 = c + d V"))
    k2_slope: float = field(metadata=unit("hp/(degF mph)", "d"))
    drag_constant: float = field(metadata=unit("lb", "F_drag = e + f V^2"))
    drag_quadratic: float = field(metadata=unit("lb/mph^2", "f"))
    power_conversion: float = field(metadata=unit("lb mph/hp", "hp = lb mph / 375"))
    engine_brake_power: float = field(metadata=unit("hp", "engine brake"))
    emergency_coefficient: float = field(metadata=unit("degF/(lb mph^2)", "T_e = k W V^2"))
    initial_temperature: float = field(metadata=unit("degF", "T_0 at the top"))
    ambient_temperature: float = field(metadata=unit("degF", "T_inf"))
    temperature_limit: float = field(metadata=unit("degF", "limit on T_f + T_e"))
    weight_step: float = field(metadata=unit("lb", "between weight classes"))
    max_speed: int = field(metadata=unit("mph", "highest speed tried"))
    max_weight: float = field(metadata=unit("lb", "design vehicle"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_positive(
            self,
            "k1_factor",
            "k1_intercept",
            "k2_intercept",
            "power_conversion",
            "weight_step",
            "max_weight",
            "temperature_limit",
        )
        for name in (
            "k1_slope",
            "k2_slope",
            "drag_constant",
            "drag_quadratic",
            "engine_brake_power",
            "emergency_coefficient",
        ):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"GsrsConstants.{name} must be >= 0, got {getattr(self, name)!r}")
        lo, hi = MAX_SPEED_RANGE
        if not (float(self.max_speed).is_integer() and lo <= self.max_speed <= hi):
            raise ValueError(
                f"GsrsConstants.max_speed must be a whole number in [{lo}, {hi}] "
                f"mph, got {self.max_speed!r}"
            )
        if not self.temperature_limit > self.ambient_temperature:
            raise ValueError(
                "GsrsConstants.temperature_limit must be > ambient_temperature, got "
                f"{self.temperature_limit!r} <= {self.ambient_temperature!r}"
            )

    @classmethod
    def from_asset(cls, name: str = ASSET, **overrides) -> GsrsConstants:
        return from_asset(cls, name, **overrides)


@lru_cache(maxsize=1)
def default_constants() -> GsrsConstants:
    return GsrsConstants.from_asset()


# ----------------------------------------------------------------------------- checks
def _grade(value, name: str = "grade") -> float:
    return scalar_in_range(name, value, -1.0, 1.0, lo_open=True, hi_open=True)  # [-]


def _length(value, name: str = "length_mi") -> float:
    return scalar_in_range(name, value, 0.0, LENGTH_MAX)  # [mi]


def _speed(value) -> float:
    return scalar_in_range("speed_mph", value, float(MAX_SPEED_RANGE[0]), float(MAX_SPEED_RANGE[1]))


def _weight(value, name: str = "weight_lb") -> float:
    return scalar_in_range(name, value, 0.0, WEIGHT_MAX, lo_open=True)  # [lb]


def _temperature(name: str, value, default: float) -> float:
    return default if value is None else scalar_in_range(name, value, *TEMPERATURE_RANGE)  # [F]


def check_segments(segments) -> tuple[tuple[float, float], ...]:
    """``segments`` as ``((grade, length_mi), ...)``; the error names the segment and field."""
    if isinstance(segments, str):
        segments = parse_segments(segments)
    try:
        items = list(segments)
    except TypeError as exc:
        raise ValueError(
            f"segments must be a sequence of (grade, length_mi) pairs, got {segments!r}"
        ) from exc
    if not items:
        raise ValueError("segments must hold at least one (grade, length_mi) pair, got none")
    out = []
    for i, seg in enumerate(items):
        try:
            g, length = seg
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"segments[{i}] must be a (grade, length_mi) pair, got {seg!r}"
            ) from exc
        out.append((_grade(g, f"segments[{i}] grade"), _length(length, f"segments[{i}] length_mi")))
    return tuple(out)


def parse_segments(text: str) -> tuple[tuple[float, float], ...]:
    """``"0.06:5,0.04:2"`` -> ``((0.06, 5.0), (0.04, 2.0))`` (grade:length_mi, comma separated)."""
    out = []
    for part in str(text).split(","):
        grade, sep, length = part.partition(":")
        try:
            if not sep:
                raise ValueError
            out.append((float(grade), float(length)))
        except ValueError as exc:
            raise ValueError(
                f"segments must be 'grade:length_mi' pairs separated by commas "
                f"(e.g. '0.06:5,0.04:2'), got {text!r}"
            ) from exc
    return tuple(out)


# ----------------------------------------------------------------------------- the model
def _heat(grade, length_mi, v_mph, w_lb, t0_f, ambient_f, c: GsrsConstants) -> float:
    """One segment, unchecked: the program's T_f [F]."""
    k1 = c.k1_factor * (c.k1_intercept + c.k1_slope * v_mph)  # [1/h]
    k2 = 1.0 / (c.k2_intercept + c.k2_slope * v_mph)  # [F/hp]
    f_drag = c.drag_constant + c.drag_quadratic * v_mph**2  # [lb]
    hp_b = (w_lb * grade - f_drag) * v_mph / c.power_conversion - c.engine_brake_power  # [hp]
    return t0_f + (ambient_f - t0_f + k2 * hp_b) * (1.0 - math.exp(-k1 * length_mi / v_mph))


def _chain(segments, v_mph, w_lb, t0_f, ambient_f, c: GsrsConstants) -> float:
    t = t0_f  # [F]
    for grade, length_mi in segments:
        t = _heat(grade, length_mi, v_mph, w_lb, t, ambient_f, c)
    return t


def gsrs_brake_power(
    grade: float, speed_mph: float, weight_lb: float, constants: GsrsConstants | None = None
) -> float:
    """HP_b = (W theta - F_drag) V / 375 - 63.3 [hp], the power into the brakes (may be < 0)."""
    c = default_constants() if constants is None else constants
    v, w = _speed(speed_mph), _weight(weight_lb)  # [mph], [lb]
    f_drag = c.drag_constant + c.drag_quadratic * v**2  # [lb]
    return (w * _grade(grade) - f_drag) * v / c.power_conversion - c.engine_brake_power


def gsrs_segment_temperature(
    grade: float,
    length_mi: float,
    speed_mph: float,
    weight_lb: float,
    t0_f: float | None = None,
    ambient_f: float | None = None,
    constants: GsrsConstants | None = None,
) -> float:
    """Brake temperature [F] at the end of one segment of ``grade`` [-, positive downhill] and
    ``length_mi`` [mi] at ``speed_mph`` [mph] for a ``weight_lb`` [lb] vehicle, from ``t0_f`` [F]
    at its top (default 150 F) with ``ambient_f`` [F] air (default 90 F)."""
    c = default_constants() if constants is None else constants
    g, length = _grade(grade), _length(length_mi)
    v, w = _speed(speed_mph), _weight(weight_lb)
    t0 = _temperature("t0_f", t0_f, c.initial_temperature)
    ambient = _temperature("ambient_f", ambient_f, c.ambient_temperature)
    return _heat(g, length, v, w, t0, ambient, c)


def gsrs_profile_temperature(
    segments,
    speed_mph: float,
    weight_lb: float,
    t0_f: float | None = None,
    ambient_f: float | None = None,
    constants: GsrsConstants | None = None,
) -> float:
    """Brake temperature [F] at the bottom of ``segments`` ((grade, length_mi) pairs, top first),
    each segment's end temperature starting the next, at constant ``speed_mph`` [mph]."""
    c = default_constants() if constants is None else constants
    segs = check_segments(segments)
    v, w = _speed(speed_mph), _weight(weight_lb)
    t0 = _temperature("t0_f", t0_f, c.initial_temperature)
    ambient = _temperature("ambient_f", ambient_f, c.ambient_temperature)
    return _chain(segs, v, w, t0, ambient, c)


def gsrs_emergency_temperature(
    speed_mph: float, weight_lb: float, constants: GsrsConstants | None = None
) -> float:
    """T_e = 3.11e-7 W V^2 [F], the rise of an emergency stop from ``speed_mph`` [mph]."""
    c = default_constants() if constants is None else constants
    return c.emergency_coefficient * _weight(weight_lb) * _speed(speed_mph) ** 2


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
    w_max = _weight(c.max_weight if max_weight_lb is None else max_weight_lb, "max_weight_lb")
    w_min = (
        None
        if min_weight_lb is None
        else scalar_in_range("min_weight_lb", min_weight_lb, 0.0, w_max, lo_open=True)
    )
    t0 = _temperature("t0_f", t0_f, c.initial_temperature)
    ambient = _temperature("ambient_f", ambient_f, c.ambient_temperature)
    limit = (
        c.temperature_limit
        if limit_f is None
        else scalar_in_range("limit_f", limit_f, ambient, TEMPERATURE_RANGE[1], lo_open=True)
    )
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
            t_f = _chain(segs, float(v), w, t0, ambient, c)  # [F]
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


# ----------------------------------------------------------------------------- command
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--grade",
        type=float,
        default=None,
        help="downgrade of a single segment as a fraction (0.06 = 6 %%)",
    )
    parser.add_argument("--length-mi", type=float, default=None, help="length of that segment [mi]")
    parser.add_argument(
        "--segments",
        default=None,
        help="several segments, top first: 'grade:length_mi,...' "
        "(e.g. '0.06:5,0.04:2'); instead of --grade/--length-mi",
    )
    parser.add_argument(
        "--max-weight-lb",
        type=float,
        default=None,
        help="heaviest weight class [lb] (default 80000)",
    )
    parser.add_argument(
        "--min-weight-lb",
        type=float,
        default=None,
        help="list every class down to this weight [lb] (default: as the "
        "program, down to the first class at the maximum speed)",
    )
    parser.add_argument(
        "--limit-f",
        type=float,
        default=None,
        help="limit on T_f + T_e [F] (default 500; the program offers 500, 530)",
    )
    parser.add_argument(
        "--t0-f", type=float, default=None, help="brake temperature at the top [F] (default 150)"
    )
    parser.add_argument(
        "--ambient-f", type=float, default=None, help="ambient temperature [F] (default 90)"
    )
    parser.add_argument(
        "--max-speed-mph",
        type=int,
        default=None,
        help="highest whole speed tried [mph] (default 65)",
    )
    parser.add_argument(
        "--out", default="out/gsrs", help="output directory for gsrs_table.csv and gsrs_table.md"
    )


def _profile(grade, length_mi, segments):
    if segments is not None:
        if grade is not None or length_mi is not None:
            raise ValueError("give either segments or grade and length_mi, not both")
        return check_segments(segments)
    if grade is None or length_mi is None:
        raise ValueError(
            "grade and length_mi are both needed without segments, got "
            f"grade={grade!r}, length_mi={length_mi!r}"
        )
    return check_segments([(grade, length_mi)])


def run(
    grade: float | None = None,
    length_mi: float | None = None,
    segments: str | Sequence | None = None,
    max_weight_lb: float | None = None,
    min_weight_lb: float | None = None,
    limit_f: float | None = None,
    t0_f: float | None = None,
    ambient_f: float | None = None,
    max_speed_mph: int | None = None,
    out: str = "out/gsrs",
) -> GsrsTable:
    """Compute the table, print it (Markdown) and write ``gsrs_table.csv`` and
    ``gsrs_table.md`` to ``out``. Returns the :class:`GsrsTable`."""
    segs = _profile(grade, length_mi, segments)
    table = weight_specific_speeds(
        segs, max_weight_lb, limit_f, min_weight_lb, t0_f, ambient_f, max_speed_mph
    )
    out_path = rp.out_dir(out)
    text = table.to_markdown()
    csv_path = table.to_csv(out_path / "gsrs_table.csv")
    md_path = out_path / "gsrs_table.md"
    md_path.write_text(text)
    print(text, end="")
    log.info("gsrs: %d weight classes; wrote %s and %s", len(table.rows), csv_path, md_path)
    return table


__all__ = [
    "COLUMNS",
    "GsrsConstants",
    "GsrsRow",
    "GsrsTable",
    "add_arguments",
    "check_segments",
    "default_constants",
    "gsrs_brake_power",
    "gsrs_emergency_temperature",
    "gsrs_profile_temperature",
    "gsrs_segment_temperature",
    "parse_segments",
    "run",
    "weight_specific_speeds",
]


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
