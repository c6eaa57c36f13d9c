"""The safety metrics' thresholds and result records (what :func:`~truckgym.envs.metrics.safety.
summarize` and :class:`~truckgym.envs.metrics.safety.SafetyAccumulator` give)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

from truckgym.envs.params import check_fields_finite, from_asset, unit

__all__ = [
    "BrakeTemperatureStats",
    "SafetyParams",
    "SafetySummary",
    "TireForceStats",
    "safety_params",
]


@dataclass(frozen=True)
class SafetyParams:
    """Safety thresholds (assets/metrics/safety.toml)."""

    brake_temperature_limit: float = field(metadata=unit("degC", "brake fade limit"))

    def __post_init__(self) -> None:
        check_fields_finite(self)


@lru_cache(maxsize=1)
def safety_params() -> SafetyParams:
    return from_asset(SafetyParams, "metrics/safety.toml")


@dataclass(frozen=True)
class TireForceStats:
    """r.m.s. and peak |.| of each tire's F_x, F_y, F_z [N] and M_z [N m] over a run (tuples
    per wheel, :data:`WHEELS` order), plus the smallest normal load (wheel unloading)."""

    rms_fx: tuple[float, ...]
    rms_fy: tuple[float, ...]
    rms_fz: tuple[float, ...]
    rms_mz: tuple[float, ...]
    peak_fx: tuple[float, ...]
    peak_fy: tuple[float, ...]
    peak_fz: tuple[float, ...]
    peak_mz: tuple[float, ...]
    min_fz: tuple[float, ...]

    def __post_init__(self) -> None:
        n = len(self.rms_fx)
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            if len(v) != n or not all(math.isfinite(x) and x >= 0.0 for x in v):
                raise ValueError(f"TireForceStats.{name} must be {n} finite values >= 0, got {v}")


@dataclass(frozen=True)
class BrakeTemperatureStats:
    """Brake temperatures [degC] per brake over a run."""

    limit: float  # [degC]
    max: tuple[float, ...]
    mean: tuple[float, ...]
    final: tuple[float, ...]
    time_above_limit: tuple[float, ...]  # [s] per brake
    time_any_above_limit: float  # [s] with at least one brake above the limit

    def __post_init__(self) -> None:
        check_fields_finite(self)
        if any(t < 0.0 for t in self.time_above_limit) or self.time_any_above_limit < 0.0:
            raise ValueError("BrakeTemperatureStats: times must be >= 0")


@dataclass(frozen=True, kw_only=True)
class SafetySummary:
    """Safety metrics of a run; angles [rad], accelerations [m/s^2], offsets [m], times [s]."""

    dt: float  # [s]
    n_samples: int
    max_abs_ltr_axle: tuple[float, ...]  # per axle, AXLES order
    max_abs_ltr_vehicle: float
    time_wheel_lift: float  # [s] with at least one wheel at Fz = 0
    max_abs_roll: float
    max_abs_sideslip: float
    max_abs_lateral_acceleration: float
    rms_lateral_acceleration: float
    max_abs_yaw_rate: float  # [rad/s]
    max_abs_slip: tuple[float, ...]  # per wheel [-]
    max_abs_slip_angle: tuple[float, ...]  # per wheel [rad]
    tires: TireForceStats
    max_abs_lateral_offset: float | None = None  # None when not tracked
    rms_lateral_offset: float | None = None
    brakes: BrakeTemperatureStats | None = None
    rms_roll: float = 0.0  # body roll [rad]
    rms_sideslip: float = 0.0  # body sideslip [rad]
    rms_slip_angle: tuple[float, ...] = ()  # per wheel [rad]
    max_abs_wheel_roll: tuple[float, ...] | None = None  # per wheel [rad], None: not tracked
    rms_wheel_roll: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if not (self.dt > 0.0 and isinstance(self.n_samples, int) and self.n_samples >= 0):
            raise ValueError(
                f"SafetySummary: need dt > 0 and n_samples >= 0, got {self.dt}, {self.n_samples}"
            )
        for name in self.__dataclass_fields__:
            v = getattr(self, name)
            vals = v if isinstance(v, tuple) else (v,) if isinstance(v, float) else ()
            if not all(math.isfinite(x) and x >= 0.0 for x in vals):
                raise ValueError(f"SafetySummary.{name} must be finite and >= 0, got {v!r}")
        if any(x > 1.0 for x in (*self.max_abs_ltr_axle, self.max_abs_ltr_vehicle)):
            raise ValueError("SafetySummary: |LTR| cannot exceed 1")

    @property
    def duration(self) -> float:
        return self.n_samples * self.dt
