"""The driveline's parameters (``assets/vehicle/driveline.toml``): engine maps, gearbox, drive
axle and shift schedule, validated (the model: :mod:`truckgym.envs.vehicle.driveline`)."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from truckgym.envs.params import check_fields_finite, from_asset, unit

_TABLES = ("engine_speed_points", "full_load_torque", "motoring_torque")


@dataclass(frozen=True, kw_only=True)
class DrivelineParams:
    """Engine, gearbox, axle, shift schedule and retarder (assets/vehicle/driveline.toml)."""

    engine_speed_points: tuple[float, ...] = field(metadata=unit("rpm", "engine map speeds"))
    full_load_torque: tuple[float, ...] = field(metadata=unit("N m", "full-load torque"))
    motoring_torque: tuple[float, ...] = field(metadata=unit("N m", "motoring (drag) torque <= 0"))
    idle_speed: float = field(metadata=unit("rpm", "low idle"))
    max_engine_speed: float = field(metadata=unit("rpm", "governor speed (full load = 0)"))
    overspeed_limit: float = field(metadata=unit("rpm", "overrun limit; forces an upshift"))
    engine_inertia: float = field(metadata=unit("kg m^2", "engine + flywheel"))
    prop_shaft_inertia: float = field(metadata=unit("kg m^2", "gearbox output + prop shaft"))
    gear_ratios: tuple[float, ...] = field(metadata=unit("-", "gearbox ratios, gear 1 first"))
    gear_efficiencies: tuple[float, ...] = field(metadata=unit("-", "gearbox efficiency per gear"))
    final_drive_ratio: float = field(metadata=unit("-", "drive axle ratio i_0"))
    final_drive_efficiency: float = field(metadata=unit("-", "drive axle efficiency"))
    driven_wheels: int = field(metadata=unit("-", "number of driven wheels"))
    upshift_speed: float = field(metadata=unit("rpm", "upshift above"))
    downshift_speed: float = field(metadata=unit("rpm", "downshift below"))
    engine_brake_min_speed: float = field(metadata=unit("rpm", "hold-gear: downshift below"))
    engine_brake_max_speed: float = field(metadata=unit("rpm", "hold-gear: target at most"))
    launch_speed: float = field(metadata=unit("rpm", "clutch slips below"))
    shift_time: float = field(metadata=unit("s", "torque interruption per shift"))
    min_shift_interval: float = field(metadata=unit("s", "minimum time between shifts"))
    reversal_delay: float = field(metadata=unit("s", "minimum time before a reverse shift"))

    def __post_init__(self) -> None:
        name = type(self).__name__
        for f in (*_TABLES, "gear_ratios", "gear_efficiencies"):
            try:
                vals = tuple(float(x) for x in getattr(self, f))
            except TypeError as exc:
                raise ValueError(f"{name}.{f} must be a sequence of numbers") from exc
            if not all(math.isfinite(x) for x in vals):
                raise ValueError(f"{name}.{f} must be finite, got {vals!r}")
            object.__setattr__(self, f, vals)
        check_fields_finite(self)
        n = len(self.engine_speed_points)
        if n < 2 or any(len(getattr(self, t)) != n for t in _TABLES):
            raise ValueError(
                f"{name}.engine_speed_points, full_load_torque, motoring_torque must have the "
                f"same length >= 2, got {[len(getattr(self, t)) for t in _TABLES]}"
            )
        sp = self.engine_speed_points
        if any(b <= a for a, b in itertools.pairwise(sp)) or sp[0] < 0.0:
            raise ValueError(f"{name}.engine_speed_points must be >= 0 and increasing, got {sp}")
        if any(t > 0.0 for t in self.motoring_torque):
            raise ValueError(f"{name}.motoring_torque must be <= 0 N m, got {self.motoring_torque}")
        if any(t < 0.0 for t in self.full_load_torque):
            raise ValueError(f"{name}.full_load_torque must be >= 0 N m")
        if not 0.0 < self.idle_speed < self.launch_speed <= self.downshift_speed:
            raise ValueError(
                f"{name}: need 0 < idle_speed < launch_speed <= downshift_speed [rpm], got "
                f"{self.idle_speed}, {self.launch_speed}, {self.downshift_speed}"
            )
        if not self.downshift_speed < self.upshift_speed < self.max_engine_speed:
            raise ValueError(
                f"{name}: need downshift_speed < upshift_speed < max_engine_speed [rpm], got "
                f"{self.downshift_speed}, {self.upshift_speed}, {self.max_engine_speed}"
            )
        if not self.max_engine_speed <= self.overspeed_limit:
            raise ValueError(f"{name}.overspeed_limit must be >= max_engine_speed [rpm]")
        if not (
            self.downshift_speed
            <= self.engine_brake_min_speed
            < self.engine_brake_max_speed
            <= self.max_engine_speed
        ):
            raise ValueError(
                f"{name}: need downshift_speed <= engine_brake_min_speed < "
                f"engine_brake_max_speed <= max_engine_speed [rpm]"
            )
        if sp[0] > self.idle_speed or sp[-1] < self.max_engine_speed:
            raise ValueError(f"{name}.engine_speed_points must cover idle to max_engine_speed")
        g = self.gear_ratios
        if not g or any(r <= 0.0 for r in g) or any(b >= a for a, b in itertools.pairwise(g)):
            raise ValueError(f"{name}.gear_ratios must be > 0 and decreasing, got {g}")
        if len(self.gear_efficiencies) != len(g) or not all(
            0.0 < e <= 1.0 for e in self.gear_efficiencies
        ):
            raise ValueError(
                f"{name}.gear_efficiencies must have one value in (0, 1] per gear "
                f"({len(g)}), got {self.gear_efficiencies}"
            )
        # Hysteresis: after any upshift the engine must land above the downshift speed, or a
        # steady speed would shift up and straight back down.
        for k in range(len(g) - 1):
            if self.upshift_speed * g[k + 1] / g[k] <= self.downshift_speed:
                raise ValueError(
                    f"{name}: upshift {k + 1}->{k + 2} lands at "
                    f"{self.upshift_speed * g[k + 1] / g[k]:.0f} rpm <= downshift_speed "
                    f"{self.downshift_speed:g} rpm (gear steps too large for the hysteresis)"
                )
        if self.final_drive_ratio <= 0.0:
            raise ValueError(f"{name}.final_drive_ratio must be > 0, got {self.final_drive_ratio}")
        if not 0.0 < self.final_drive_efficiency <= 1.0:
            raise ValueError(f"{name}.final_drive_efficiency must be in (0, 1]")
        if isinstance(self.driven_wheels, bool) or self.driven_wheels != int(self.driven_wheels):
            raise ValueError(f"{name}.driven_wheels must be an integer")
        if not 1 <= self.driven_wheels <= 6:
            raise ValueError(f"{name}.driven_wheels must be in [1, 6], got {self.driven_wheels}")
        for f in (
            "engine_inertia",
            "prop_shaft_inertia",
            "shift_time",
            "min_shift_interval",
            "reversal_delay",
        ):
            if getattr(self, f) < 0.0:
                raise ValueError(f"{name}.{f} must be >= 0, got {getattr(self, f)!r}")
        if self.min_shift_interval < self.shift_time:
            raise ValueError(f"{name}.min_shift_interval must be >= shift_time")

    @property
    def n_gears(self) -> int:
        return len(self.gear_ratios)

    @classmethod
    def from_asset(cls, name: str = "vehicle/driveline.toml", **overrides) -> DrivelineParams:
        return from_asset(cls, name, **overrides)


__all__ = ["DrivelineParams"]
