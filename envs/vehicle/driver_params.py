"""The driver's calibration (``assets/vehicle/driver.toml``): path-follower look-ahead and
steering limits, the speed controller's gains and its design model of the truck (mass and the
drive, retarder and brake capacities that a vehicle config sets). The models that use it are in
:mod:`truckgym.envs.vehicle.driver`."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

from truckgym.envs.params import check_fields_finite, from_asset, unit
from truckgym.envs.vehicle.params import G

#: the design capacities a vehicle config gives its driver (its [driver] table)
DESIGN_FIELDS = ("drive_force_max", "drive_power_max", "retarder_force_max", "brake_force_max")
#: what a vehicle config derives for its driver: the gross mass and the wheelbase (front axle
#: to the tandem centre, the equivalent rear axle of low-speed kinematics)
DERIVED_FIELDS = ("mass", "wheelbase")


# ----------------------------------------------------------------------------- parameters
@dataclass(frozen=True, kw_only=True)
class DriverParams:
    """Driver calibration (``assets/vehicle/driver.toml``).

    The longitudinal fields are the *driver's design model* of the truck (its mass and the
    forces it believes are available); the real forces come from the driveline and brakes.
    """

    # --- steering (pure pursuit)
    wheelbase: float = field(metadata=unit("m", "front axle to the equivalent rear axle"))
    lookahead_base: float = field(metadata=unit("m", "L0 of L_d = L0 + t_la v"))
    lookahead_time: float = field(metadata=unit("s", "t_la of L_d = L0 + t_la v"))
    lookahead_min: float = field(metadata=unit("m", "lower clip of L_d"))
    lookahead_max: float = field(metadata=unit("m", "upper clip of L_d"))
    max_steer_angle: float = field(metadata=unit("deg", "road-wheel (bicycle) angle bound"))
    max_steer_rate: float = field(metadata=unit("deg/s", "road-wheel steering rate bound"))
    understeer_gradient: float = field(metadata=unit("deg/g", "feed-forward K_us; 0 = off"))
    # --- speed (PI + blending)
    mass: float = field(metadata=unit("kg", "vehicle mass of the design model"))
    speed_kp: float = field(metadata=unit("1/s", "proportional gain, acceleration per m/s"))
    speed_ki: float = field(metadata=unit("1/s^2", "integral gain, acceleration per m"))
    target_rate: float = field(metadata=unit("m/s^2", "slew rate of the reference speed"))
    grade_feedforward: float = field(metadata=unit("-", "gain on m g sin(theta)"))
    drive_force_max: float = field(metadata=unit("N", "tractive force at full throttle"))
    drive_power_max: float = field(metadata=unit("W", "power at the wheels, full throttle"))
    retarder_force_max: float = field(metadata=unit("N", "retarder force at full retarder"))
    brake_force_max: float = field(metadata=unit("N", "service brake force at full pedal"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        checks = {
            "wheelbase": (0.0, 20.0, True),
            "lookahead_base": (0.0, 200.0, False),
            "lookahead_time": (0.0, 10.0, False),
            "lookahead_min": (0.0, 200.0, True),
            "lookahead_max": (0.0, 500.0, True),
            "max_steer_angle": (0.0, 60.0, True),
            "max_steer_rate": (0.0, 1000.0, True),
            "understeer_gradient": (-10.0, 20.0, False),
            "mass": (0.0, 1e6, True),
            "speed_kp": (0.0, 100.0, True),
            "speed_ki": (0.0, 100.0, False),
            "target_rate": (0.0, 20.0, True),
            "grade_feedforward": (0.0, 1.0, False),
            "drive_force_max": (0.0, 1e7, True),
            "drive_power_max": (0.0, 1e8, True),
            "retarder_force_max": (0.0, 1e7, False),
            "brake_force_max": (0.0, 1e7, True),
        }
        for name, (lo, hi, lo_open) in checks.items():
            v = getattr(self, name)
            if (v <= lo if lo_open else v < lo) or v > hi:
                left = "(" if lo_open else "["
                raise ValueError(f"DriverParams.{name} must be in {left}{lo:g}, {hi:g}], got {v!r}")
        if self.lookahead_max < self.lookahead_min:
            raise ValueError(
                "DriverParams.lookahead_max must be >= lookahead_min, got "
                f"{self.lookahead_max!r} < {self.lookahead_min!r}"
            )

    @classmethod
    def from_asset(cls, relative_path: str = "vehicle/driver.toml", **overrides) -> DriverParams:
        """The driver calibration; its design model of the truck (``mass`` and the
        :data:`DESIGN_FIELDS` capacities, the :data:`DERIVED_FIELDS`) comes from the default
        vehicle unless given: a vehicle
        config (:class:`~truckgym.envs.vehicle.config.VehicleConfig`) sets them for its own."""
        missing = [k for k in (*DERIVED_FIELDS, *DESIGN_FIELDS) if k not in overrides]
        if missing:
            from truckgym.envs.vehicle.config import default_config

            d = default_config().driver
            overrides = {**{k: getattr(d, k) for k in missing}, **overrides}
        return from_asset(cls, relative_path, **overrides)

    @property
    def max_steer(self) -> float:
        """Steering angle bound [rad]."""
        return math.radians(self.max_steer_angle)

    @property
    def max_steer_rate_rad(self) -> float:
        """Steering rate bound [rad/s]."""
        return math.radians(self.max_steer_rate)

    @property
    def understeer_rad(self) -> float:
        """Understeer gradient [rad per m/s^2]."""
        return math.radians(self.understeer_gradient) / G


@functools.cache
def default_params() -> DriverParams:
    """The packaged calibration (cached)."""
    return DriverParams.from_asset()
