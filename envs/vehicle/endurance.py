"""Endurance (auxiliary) brakes: a hydrodynamic retarder or an exhaust brake.

A long descent is driven on the endurance brake; what it cannot take goes into the drums. The
two kinds differ in where they act and how they are commanded, and the driveline steps them
(:class:`~truckgym.envs.vehicle.driveline.Driveline`):

* **Hydrodynamic retarder** (:class:`RetarderParams`, ``assets/vehicle/endurance/
  hydrodynamic_retarder.toml``): on the prop shaft, after the gearbox, so it brakes in any gear
  and during shifts. Proportional: the lever sets the chamber fill f, which follows it with a
  first-order lag. Torque at the shaft T = f min(T_max, T_max (w / w_knee)^2, P_max / w).
* **Exhaust brake** (:class:`ExhaustBrakeParams`, ``exhaust_brake.toml``): a valve in the
  exhaust that raises the engine's pumping loss. It adds the tabulated torque at the flywheel
  to the motoring drag, so it works only with the clutch closed, in gear and with the
  accelerator released. On/off: on while the lever is above ``on_threshold``; the valve's
  effect follows with a first-order lag.

Both report the power they absorb [W] (``DrivelineState.retarder_power``): heat that leaves by
the retarder's oil cooler or the exhaust, not by the drums.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

from truckgym.envs.params import check_fields_finite, check_positive, from_asset, unit

RPM = math.pi / 30.0  # [rad/s] per rpm


@dataclass(frozen=True)
class RetarderParams:
    """Secondary hydrodynamic retarder (``endurance/hydrodynamic_retarder.toml``)."""

    max_torque: float = field(metadata=unit("N m", "retarder torque at the prop shaft"))
    max_power: float = field(metadata=unit("W", "retarder power limit"))
    knee_speed: float = field(metadata=unit("rpm", "shaft speed of full torque"))
    time_constant: float = field(metadata=unit("s", "chamber fill lag"))

    kind = "retarder"

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_positive(self, "max_torque", "max_power", "knee_speed")
        if self.time_constant < 0.0:
            raise ValueError(
                f"RetarderParams.time_constant must be >= 0 s, got {self.time_constant}"
            )

    @classmethod
    def from_asset(
        cls, name: str = "vehicle/endurance/hydrodynamic_retarder.toml", **overrides
    ) -> RetarderParams:
        return from_asset(cls, name, **overrides)

    def shaft_torque(self, shaft_speed: float, level: float = 1.0) -> float:
        """Steady braking torque at the prop shaft [N m] (>= 0) at fill ``level`` and
        ``shaft_speed`` [rad/s]; 0 at or below zero speed (it brakes forward rotation only)."""
        if not shaft_speed > 0.0:
            return 0.0
        x = shaft_speed / (self.knee_speed * RPM)
        t = min(self.max_torque, self.max_torque * x * x)
        if self.max_power < t * shaft_speed:
            t = self.max_power / shaft_speed
        return level * t

    def max_power_at(self, shaft_speed: float) -> float:
        """[W] absorbed at full fill at ``shaft_speed`` [rad/s]."""
        return self.shaft_torque(shaft_speed) * max(shaft_speed, 0.0)


@dataclass(frozen=True)
class ExhaustBrakeParams:
    """On/off exhaust brake: extra engine torque against the table's speeds
    (``endurance/exhaust_brake.toml``)."""

    engine_speed_points: tuple[float, ...] = field(metadata=unit("rpm"))
    torque: tuple[float, ...] = field(metadata=unit("N m", "braking torque at the flywheel, >= 0"))
    time_constant: float = field(metadata=unit("s", "valve and back-pressure lag"))
    on_threshold: float = field(metadata=unit("-", "lever level above which it is on"))

    kind = "exhaust"

    def __post_init__(self) -> None:
        pts = tuple(float(x) for x in self.engine_speed_points)
        tq = tuple(float(x) for x in self.torque)
        object.__setattr__(self, "engine_speed_points", pts)
        object.__setattr__(self, "torque", tq)
        check_fields_finite(self)
        name = type(self).__name__
        if len(pts) < 2 or len(pts) != len(tq):
            raise ValueError(
                f"{name}.engine_speed_points and torque must have the same length >= 2, got "
                f"{len(pts)} and {len(tq)}"
            )
        if not all(math.isfinite(x) for x in (*pts, *tq)):
            raise ValueError(f"{name}.engine_speed_points and torque must be finite")
        if any(b <= a for a, b in itertools.pairwise(pts)):
            raise ValueError(f"{name}.engine_speed_points must increase, got {pts}")
        if min(tq) < 0.0:
            raise ValueError(f"{name}.torque must be >= 0 N m (a braking torque), got {tq}")
        if self.time_constant < 0.0:
            raise ValueError(f"{name}.time_constant must be >= 0 s, got {self.time_constant}")
        if not 0.0 <= self.on_threshold < 1.0:
            raise ValueError(f"{name}.on_threshold must be in [0, 1), got {self.on_threshold}")

    @classmethod
    def from_asset(
        cls, name: str = "vehicle/endurance/exhaust_brake.toml", **overrides
    ) -> ExhaustBrakeParams:
        return from_asset(cls, name, **overrides)

    def engine_torque(self, engine_speed: float) -> float:
        """Braking torque at the flywheel when fully on [N m] (>= 0), ``engine_speed`` [rad/s];
        the table's end values outside it."""
        x = engine_speed / RPM
        xs, ys = self.engine_speed_points, self.torque
        if x <= xs[0]:
            return ys[0]
        if x >= xs[-1]:
            return ys[-1]
        for i in range(1, len(xs)):
            if x <= xs[i]:
                return ys[i - 1] + (ys[i] - ys[i - 1]) * (x - xs[i - 1]) / (xs[i] - xs[i - 1])
        return ys[-1]  # pragma: no cover


EnduranceBrake = RetarderParams | ExhaustBrakeParams

#: the kinds a vehicle TOML may name, and the parameter class of each
ENDURANCE_KINDS: dict[str, type] = {"retarder": RetarderParams, "exhaust": ExhaustBrakeParams}


def lag(state: float, target: float, dt: float, tau: float) -> float:
    """Exact first-order update of ``state`` towards ``target`` over ``dt`` [s] (dt-independent)."""
    return target if tau <= 0.0 else state + (target - state) * (1.0 - math.exp(-dt / tau))


__all__ = ["ENDURANCE_KINDS", "EnduranceBrake", "ExhaustBrakeParams", "RetarderParams", "lag"]
