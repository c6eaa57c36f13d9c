"""Validated settings shared by the evaluator's sweeps (frozen, errors name the argument)."""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from dataclasses import dataclass

#: [km/h] what the env's target_speed action can ask for (envs.truck_env.TARGET_SPEED_RANGE)
SPEED_RANGE = (10.0, 110.0)
#: [%] steepest descent the roads library builds (envs.roads.alignment.MAX_GRADE = 0.12)
MAX_SLOPE_PCT = 12.0


def values(name: str, v, lo: float, hi: float, *, lo_open: bool = False,
           unit: str = "") -> tuple[float, ...]:  # fmt: skip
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


def positive_int(name: str, v, lo: int = 1) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    return v


def roughness(name: str, v) -> str | None:
    """ISO 8608 class A-H, or None / "smooth" for a road without roughness."""
    from truckgym.envs.roads.roughness import CLASSES

    if v is None or v == "smooth":
        return None
    if isinstance(v, str) and v.upper() in CLASSES:
        return v.upper()
    raise ValueError(f"{name} must be one of {', '.join(CLASSES)} or 'smooth', got {v!r}")


def adhesion(name: str, v) -> str | float:
    """A surface condition name or theta in (0, 1.2] (a numeric string is a theta)."""
    from truckgym.envs.roads.surface import theta_of

    if isinstance(v, str):
        with contextlib.suppress(ValueError):
            v = float(v)
    theta_of(v, name)  # raises naming the argument
    return v if isinstance(v, str) else float(v)


def tire_model(name: str, v) -> str:
    from truckgym.envs.vehicle.truck import ALL_TIRE_MODELS

    if v not in ALL_TIRE_MODELS:
        raise ValueError(f"{name} must be one of {ALL_TIRE_MODELS}, got {v!r}")
    return v


def rate(name: str, v, physics_hz: float) -> float:
    """A control rate [Hz] that divides the physics rate."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number of Hz, got {v!r}") from None
    if not (math.isfinite(f) and 0.0 < f <= physics_hz):
        raise ValueError(f"{name} must be in (0, {physics_hz:g}] Hz, got {v!r}")
    n = round(physics_hz / f)
    if abs(physics_hz / f - n) > 1e-9 * n:
        raise ValueError(f"{name} must divide the physics rate {physics_hz:g} Hz, got {v!r}")
    return f


@dataclass(frozen=True)
class SweepConfig:
    """One slope x speed sweep of constant-speed runs on the paper road (units in comments)."""

    slopes: tuple[float, ...]  # [%] descent grades
    speeds: tuple[float, ...]  # [km/h] cruise targets (and initial speeds)
    roughness_class: str | None = "B"  # ISO 8608 class, None = smooth
    adhesion: str | float = "dry_asphalt"  # condition name or theta [-]
    tire_model: str = "lugre"
    vehicle: str = "rigid_6x4_exhaust"  # preset name or vehicle TOML path (the paper's truck)
    payload: float = 1.0  # [-] fraction of the rated payload
    seeds: int = 1  # runs per cell (env seeds seed, seed + 1, ...)
    seed: int = 0
    control_hz: float = 5.0  # [Hz] env control rate (the action is constant)
    physics_hz: float | None = None  # [Hz] None = DEFAULT_PHYSICS_HZ

    def __post_init__(self) -> None:
        from truckgym.envs.vehicle.truck import DEFAULT_PHYSICS_HZ

        def put(k, v):
            object.__setattr__(self, k, v)

        put("slopes", values("slopes", self.slopes, 0.0, MAX_SLOPE_PCT, lo_open=True, unit="%"))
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
        try:
            phys = float(phys)
        except (TypeError, ValueError):
            raise ValueError(
                f"physics_hz must be a number of Hz, got {self.physics_hz!r}"
            ) from None
        if not (math.isfinite(phys) and 50.0 <= phys <= 10_000.0):
            raise ValueError(f"physics_hz must be in [50, 10000] Hz, got {self.physics_hz!r}")
        put("physics_hz", phys)
        put("control_hz", rate("control_hz", self.control_hz, phys))

    @property
    def vehicle_config(self):
        from truckgym.envs.vehicle.config import VehicleConfig

        return VehicleConfig.coerce(self.vehicle, self.payload)

    @property
    def vehicle_text(self) -> str:
        c = self.vehicle_config
        return (f"`{c.name}` ({c.gross_mass / 1000:.1f} t at payload {c.payload:g}, "
                f"{c.endurance_brake_kind} endurance brake)")  # fmt: skip

    @property
    def seed_list(self) -> tuple[int, ...]:
        return tuple(range(self.seed, self.seed + self.seeds))

    @property
    def road_text(self) -> str:
        rc = "smooth" if self.roughness_class is None else f"ISO 8608 class {self.roughness_class}"
        return f"{rc}, adhesion {self.adhesion}"


__all__ = ["MAX_SLOPE_PCT", "SPEED_RANGE", "SweepConfig", "values"]
