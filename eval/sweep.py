"""Validated settings shared by the evaluator's sweeps (frozen, errors name the argument)."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from dataclasses import dataclass

from truckgym.envs import scenario
from truckgym.envs.spec import MAX_SLOPE_PCT
from truckgym.envs.spec import TARGET_SPEED_RANGE as SPEED_RANGE  # what the sweeps may ask for
from truckgym.envs.validation import PHYSICS_HZ_RANGE, rates, scalar_in_range
from truckgym.envs.vehicle.config import PAPER_VEHICLE, VehicleConfig
from truckgym.eval.criteria import CRITERIA, check_criteria

#: the seed paper's grid (its Tables 2 and 4): the default slopes and speeds of the sweeps
DEFAULT_SLOPES = tuple(float(s) for s in range(2, 11))  # [%]
DEFAULT_SPEEDS = tuple(float(v) for v in range(20, 101, 10))  # [km/h]
#: the cruise's gear choice: "auto" the automatic shift schedule (its engine-brake mode settles
#: at or below 2100 rpm), "low" the lowest gear at or below the overspeed limit (2500 rpm), the
#: descent action's "down" request held (agents.controllers.CruiseLow)
GEARS = ("auto", "low")


def values(
    name: str, v, lo: float, hi: float, *, lo_open: bool = False, unit: str = ""
) -> tuple[float, ...]:
    """A non-empty sequence of distinct finite numbers inside the interval, sorted."""
    if isinstance(v, (str, bytes)) or not isinstance(v, Sequence) or len(v) == 0:
        raise ValueError(f"{name} must be a non-empty list of numbers, got {v!r}")
    out = []
    for x in v:
        try:
            f = float(x)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must hold numbers, got {x!r}") from None
        below = f <= lo if lo_open else f < lo
        if not math.isfinite(f) or below or f > hi:
            left = "(" if lo_open else "["
            raise ValueError(f"{name} must be in {left}{lo:g}, {hi:g}] {unit}, got {x!r}".rstrip())
        out.append(f)
    if len(set(out)) != len(out):
        raise ValueError(f"{name} must not repeat a value, got {list(v)!r}")
    return tuple(sorted(out))


def slope_values(name: str, v) -> tuple[float, ...]:
    """Descent slopes [%]: :func:`values` in (0, ``MAX_SLOPE_PCT``]."""
    return values(name, v, 0.0, MAX_SLOPE_PCT, lo_open=True, unit="%")


def positive_int(name: str, v, lo: int = 1) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    return v


def roughness(name: str, v) -> str | None:
    """ISO 8608 class A-H (any case), or None / "smooth" for a road without roughness: the
    command line's forms of the envs' ``roughness_class``."""
    if v == "smooth":
        v = None
    elif isinstance(v, str):
        v = v.upper()
    return scenario.roughness_class(name, v)


def adhesion(name: str, v) -> str | float:
    """A surface condition name or theta in (0, 1.2] (a numeric string is a theta)."""
    if isinstance(v, str):
        with contextlib.suppress(ValueError):
            v = float(v)
    return scenario.adhesion(name, v)


def tire_model(name: str, v) -> str:
    return scenario.tire_model(name, v)


def rate(name: str, v, physics_hz: float) -> float:
    """A control rate [Hz] that divides the physics rate (the envs' check)."""
    try:
        return rates(v, physics_hz)[0]
    except ValueError as exc:
        raise ValueError(str(exc).replace("control_hz", name, 1)) from None


def vehicle_config(vehicle, payload: float = 1.0) -> VehicleConfig:
    """``vehicle`` (a preset name or a vehicle TOML path) at ``payload``; ``ValueError`` naming
    ``vehicle`` or ``payload``."""
    try:
        return VehicleConfig.coerce(vehicle, payload)
    except ValueError as exc:
        text = str(exc)
        if text.startswith(("vehicle", "payload")):
            raise
        # a vehicle TOML that does not build: its errors name the file, not the argument
        raise ValueError(f"vehicle {vehicle!r}: {text}") from exc


def vehicle_text(config: VehicleConfig) -> str:
    """A vehicle for a report: name, gross mass, payload fraction, endurance brake."""
    return (
        f"`{config.name}` ({config.gross_mass / 1000:.1f} t at payload {config.payload:g}, "
        f"{config.endurance_brake_kind} endurance brake)"
    )


@dataclass(frozen=True, kw_only=True)
class SweepConfig:
    """One slope x speed sweep of constant-speed runs on the paper road (units in comments)."""

    slopes: tuple[float, ...]  # [%] descent grades
    speeds: tuple[float, ...]  # [km/h] cruise targets (and initial speeds)
    roughness_class: str | None = "B"  # ISO 8608 class, None = smooth
    adhesion: str | float = "dry_asphalt"  # condition name or theta [-]
    tire_model: str = "lugre"
    vehicle: str = PAPER_VEHICLE  # preset name or vehicle TOML path (the paper's kind of truck)
    payload: float = 1.0  # [-] fraction of the rated payload
    seeds: int = 1  # runs per cell (env seeds seed, seed + 1, ...)
    seed: int = 0
    control_hz: float = 5.0  # [Hz] env control rate (the action is constant)
    physics_hz: float | None = None  # [Hz] None = DEFAULT_PHYSICS_HZ
    descent_length: float | None = None  # [m] None: the paper road's 2000 m
    height_difference: float | None = None  # [m] instead: descent length = H / slope
    criteria: tuple[str, ...] = CRITERIA  # the criteria the cells are judged by
    anti_lock: bool = True  # ABS on the service brakes (UN ECE R13 / GB 7258: N3 trucks have it)
    gear: str = "auto"  # the cruise's gear choice, one of GEARS

    def __post_init__(self) -> None:
        from truckgym.envs.vehicle.truck import DEFAULT_PHYSICS_HZ

        def put(k, v):
            object.__setattr__(self, k, v)

        put("slopes", slope_values("slopes", self.slopes))
        put("speeds", values("speeds", self.speeds, *SPEED_RANGE, unit="km/h"))
        put("roughness_class", roughness("roughness_class", self.roughness_class))
        put("adhesion", adhesion("adhesion", self.adhesion))
        put("tire_model", tire_model("tire_model", self.tire_model))
        # validated here (names the field), built again in each worker from the name
        put("payload", self.vehicle_config.payload)
        put("seeds", positive_int("seeds", self.seeds))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        phys = DEFAULT_PHYSICS_HZ if self.physics_hz is None else self.physics_hz
        phys = scalar_in_range("physics_hz", phys, *PHYSICS_HZ_RANGE)
        put("physics_hz", phys)
        put("control_hz", rate("control_hz", self.control_hz, phys))
        put("criteria", check_criteria(self.criteria))
        if not isinstance(self.anti_lock, bool):
            raise ValueError(f"anti_lock must be True or False, got {self.anti_lock!r}")
        if self.gear not in GEARS:
            raise ValueError(f"gear must be one of {GEARS}, got {self.gear!r}")
        if self.descent_length is not None and self.height_difference is not None:
            raise ValueError(
                "give descent_length or height_difference, not both, got "
                f"{self.descent_length!r} and {self.height_difference!r}"
            )
        lo, hi = scenario.DESCENT_LENGTH_RANGE
        if self.descent_length is not None:
            put("descent_length", scalar_in_range("descent_length", self.descent_length, lo, hi))
        if self.height_difference is not None:
            h = scalar_in_range(
                "height_difference",
                self.height_difference,
                *scenario.HEIGHT_DIFFERENCE_RANGE,
                lo_open=True,
            )
            for slope in self.slopes:
                if not lo <= 100.0 * h / slope <= hi:
                    raise ValueError(
                        f"height_difference / slope = {100.0 * h / slope:.6g} m at {slope:g} % "
                        f"must be in [{lo:g}, {hi:g}] m (the descent_length range), got "
                        f"height_difference={self.height_difference!r}"
                    )
            put("height_difference", h)

    def descent_length_for(self, slope_pct: float) -> float | None:
        """[m] the descent's length at ``slope_pct`` (None: the paper road's own)."""
        if self.height_difference is not None:
            return 100.0 * self.height_difference / slope_pct
        return self.descent_length

    @property
    def is_paper_road(self) -> bool:
        """The paper road as the paper drove it (its 2000 m descent): Table 2 compares."""
        return self.descent_length is None and self.height_difference is None

    def length_weight(self, task) -> float:
        """[s] a run's expected time at its speed (longest first in the pool)."""
        length = self.descent_length_for(task.slope_pct) or 2000.0
        return (length + 1720.0) / task.speed_kmh

    @property
    def descent_text(self) -> str:
        if self.height_difference is not None:
            return f"a descent of {self.height_difference:g} m height difference (length H / slope)"
        if self.descent_length is not None:
            return f"a descent of {self.descent_length:g} m"
        return "the paper road's 2000 m descent"

    @property
    def vehicle_config(self) -> VehicleConfig:
        return vehicle_config(self.vehicle, self.payload)

    @property
    def vehicle_text(self) -> str:
        return vehicle_text(self.vehicle_config)

    @property
    def seed_list(self) -> tuple[int, ...]:
        return tuple(range(self.seed, self.seed + self.seeds))

    @property
    def road_text(self) -> str:
        rc = "smooth" if self.roughness_class is None else f"ISO 8608 class {self.roughness_class}"
        return f"{rc}, adhesion {self.adhesion}"


__all__ = [
    "DEFAULT_SLOPES",
    "DEFAULT_SPEEDS",
    "GEARS",
    "MAX_SLOPE_PCT",
    "SPEED_RANGE",
    "SweepConfig",
    "adhesion",
    "positive_int",
    "rate",
    "roughness",
    "slope_values",
    "tire_model",
    "values",
    "vehicle_config",
    "vehicle_text",
]
