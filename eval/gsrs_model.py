"""The GSRS brake-temperature model in the program's US units: its constants
(``assets/eval/gsrs.toml``, :class:`GsrsConstants`), the input checks, the segment and profile
temperatures T_f, the brake power HP_b and the emergency-stop rise T_e, and the conversions
between GSRS's units and SI. The formulas and what the program does with them are in
:mod:`truckgym.eval.gsrs`; the weight-specific speed table built on them is
:mod:`truckgym.eval.gsrs_table`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

from truckgym.envs.params import check_fields_finite, check_positive, from_asset, unit
from truckgym.envs.validation import check_segment_pairs, scalar_in_range

ASSET = "eval/gsrs.toml"
MAX_SPEED_RANGE = (1, 150)  # [mph] whole speeds a table may try
LENGTH_MAX = 1000.0  # [mi] longest segment accepted
WEIGHT_MAX = 1.0e6  # [lb] heaviest vehicle accepted
TEMPERATURE_RANGE = (-100.0, 2000.0)  # [F] brake and ambient temperatures accepted


# ----------------------------------------------------------------------------- constants
@dataclass(frozen=True, kw_only=True)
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


def check_weight(value, name: str = "weight_lb") -> float:
    """A vehicle weight [lb] in (0, WEIGHT_MAX]."""
    return scalar_in_range(name, value, 0.0, WEIGHT_MAX, lo_open=True)  # [lb]


def checked_or_default(
    name: str,
    value,
    default: float | None,
    lo: float = TEMPERATURE_RANGE[0],
    hi: float = TEMPERATURE_RANGE[1],
    *,
    lo_open: bool = False,
) -> float | None:
    """``default`` when ``value`` is None, else ``value`` checked to lie in [lo, hi] (default
    the temperatures accepted, [F])."""
    return default if value is None else scalar_in_range(name, value, lo, hi, lo_open=lo_open)


def start_temperatures(t0_f, ambient_f, c: GsrsConstants) -> tuple[float, float]:
    """T_0 and T_inf [F]: as given, or GSRS's own (150 F at the top, 90 F air)."""
    t0 = checked_or_default("t0_f", t0_f, c.initial_temperature)
    return t0, checked_or_default("ambient_f", ambient_f, c.ambient_temperature)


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
    return tuple(check_segment_pairs(items, "length_mi", _grade, _length))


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


def chain_heat(segments, v_mph, w_lb, t0_f, ambient_f, c: GsrsConstants) -> float:
    """The segments chained, unchecked: each T_f [F] the next segment's T_0."""
    t = t0_f  # [F]
    for grade, length_mi in segments:
        t = _heat(grade, length_mi, v_mph, w_lb, t, ambient_f, c)
    return t


def gsrs_brake_power(
    grade: float, speed_mph: float, weight_lb: float, constants: GsrsConstants | None = None
) -> float:
    """HP_b = (W theta - F_drag) V / 375 - 63.3 [hp], the power into the brakes (may be < 0)."""
    c = default_constants() if constants is None else constants
    v, w = _speed(speed_mph), check_weight(weight_lb)  # [mph], [lb]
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
    v, w = _speed(speed_mph), check_weight(weight_lb)
    t0, ambient = start_temperatures(t0_f, ambient_f, c)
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
    v, w = _speed(speed_mph), check_weight(weight_lb)
    t0, ambient = start_temperatures(t0_f, ambient_f, c)
    return chain_heat(segs, v, w, t0, ambient, c)


def gsrs_emergency_temperature(
    speed_mph: float, weight_lb: float, constants: GsrsConstants | None = None
) -> float:
    """T_e = 3.11e-7 W V^2 [F], the rise of an emergency stop from ``speed_mph`` [mph]."""
    c = default_constants() if constants is None else constants
    return c.emergency_coefficient * check_weight(weight_lb) * _speed(speed_mph) ** 2


# ----------------------------------------------------------------------------- units
# Unit conversions (definitions, not parameters)
LB = 0.45359237  # [kg] per pound (international avoirdupois pound)
MILE = 1609.344  # [m] per international mile
MPH = MILE / 3600.0  # [m/s] per mph
HP = 745.69987158227022  # [W] per mechanical horsepower (550 ft lbf/s)
HOUR = 3600.0  # [s]
F_PER_K = 1.8  # [degF] per kelvin of difference


def f_to_c(t_f: float) -> float:
    """[F] -> [C]"""
    return (t_f - 32.0) / 1.8


def c_to_f(t_c: float) -> float:
    """[C] -> [F]"""
    return t_c * 1.8 + 32.0


__all__ = [
    "ASSET",
    "F_PER_K",
    "HOUR",
    "HP",
    "LB",
    "LENGTH_MAX",
    "MAX_SPEED_RANGE",
    "MILE",
    "MPH",
    "TEMPERATURE_RANGE",
    "WEIGHT_MAX",
    "GsrsConstants",
    "c_to_f",
    "chain_heat",
    "check_segments",
    "check_weight",
    "checked_or_default",
    "default_constants",
    "f_to_c",
    "gsrs_brake_power",
    "gsrs_emergency_temperature",
    "gsrs_profile_temperature",
    "gsrs_segment_temperature",
    "parse_segments",
    "start_temperatures",
]
