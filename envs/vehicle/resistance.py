"""Road loads of the truck: aerodynamic drag, grade and rolling forces, closed-form coast-down.

Conventions (as in ``truckgym.envs.roads``): ``grade`` is dz/ds, negative downhill, so the
road angle is ``theta = atan(grade)``; speeds are forward and >= 0; a *resisting* force is
positive when it opposes forward motion. Where a function is about a descent it takes
``downgrade = -grade > 0`` instead, so that a descent is never specified with the wrong sign.

Rolling resistance is applied by the tire wheel integrator (``WheelParams.rolling_resistance``,
0.015); nothing here adds it to the vehicle. It appears only in the closed-form oracles
(:func:`coast_down_acceleration`, :func:`steady_descent_brake_power`) that the vehicle tests and
the GSRS check use, and it is read from the same tire asset so the oracle and the simulation
use one number.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from truckgym.envs.params import check_fields_finite, from_asset, unit
from truckgym.envs.validation import finite_array, scalar_in_range
from truckgym.envs.vehicle.params import G

__all__ = [
    "MAX_GRADE",
    "RoadLoadParams",
    "aero_drag_force",
    "coast_down_acceleration",
    "default_rolling_resistance",
    "grade_force",
    "road_load_params",
    "rolling_resistance_force",
    "steady_descent_brake_power",
]

#: Steepest grade accepted [-] (the roads library's limit).
MAX_GRADE = 0.12


@dataclass(frozen=True)
class RoadLoadParams:
    """Aerodynamic and gravity constants (assets/vehicle/resistance.toml)."""

    drag_coefficient: float = field(metadata=unit("-", "aerodynamic drag coefficient C_d"))
    frontal_area: float = field(metadata=unit("m^2", "frontal area A"))
    air_density: float = field(metadata=unit("kg/m^3", "air density rho"))
    #: [m/s^2] g; the package's standard gravity unless a study sets another
    gravity: float = field(default=G, metadata=unit("m/s^2", "gravitational acceleration g"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        for name, lo, hi in (
            ("drag_coefficient", 0.0, 2.0),
            ("frontal_area", 0.0, 20.0),
            ("air_density", 0.0, 2.0),
            ("gravity", 9.0, 10.5),
        ):
            v = getattr(self, name)
            if not lo < v <= hi:
                raise ValueError(f"RoadLoadParams.{name} must be in ({lo:g}, {hi:g}], got {v!r}")

    @property
    def drag_area(self) -> float:
        """C_d A [m^2]."""
        return self.drag_coefficient * self.frontal_area

    @classmethod
    def from_asset(cls, name: str = "vehicle/resistance.toml", **overrides) -> RoadLoadParams:
        return from_asset(cls, name, **overrides)


@lru_cache(maxsize=1)
def road_load_params() -> RoadLoadParams:
    """The packaged road-load set (cached)."""
    return RoadLoadParams.from_asset()


@lru_cache(maxsize=1)
def default_rolling_resistance() -> float:
    """Rolling-resistance coefficient of the truck tire asset [-] (the wheel integrator's)."""
    from truckgym.envs.tires import WheelParams

    return WheelParams.from_asset().rolling_resistance


def _params(params: RoadLoadParams | None) -> RoadLoadParams:
    return road_load_params() if params is None else params


def _grade(name: str, grade) -> np.ndarray:
    g = finite_array(name, grade)
    if np.any(np.abs(g) > MAX_GRADE):
        raise ValueError(f"{name} must be in [{-MAX_GRADE:g}, {MAX_GRADE:g}], got {grade!r}")
    return g


def _out(x: np.ndarray):
    return float(x) if x.ndim == 0 else x


def aero_drag_force(speed, params: RoadLoadParams | None = None, headwind=0.0):
    """Aerodynamic drag 0.5 rho C_d A v_rel |v_rel| [N], positive against forward motion.

    ``speed`` [m/s] is the vehicle's forward speed; ``headwind`` [m/s] the wind speed blowing
    against the vehicle (negative for a tailwind), so v_rel = speed + headwind. Scalars give a
    float, arrays an array.
    """
    p = _params(params)
    v = finite_array("speed", speed)
    w = finite_array("headwind", headwind)
    v_rel = v + w  # [m/s]
    return _out(0.5 * p.air_density * p.drag_area * v_rel * np.abs(v_rel))


def grade_force(grade, mass, params: RoadLoadParams | None = None):
    """Gravity component along the road m g sin(theta) [N]: > 0 (resisting) uphill."""
    p = _params(params)
    g = _grade("grade", grade)
    m = finite_array("mass", mass)
    if np.any(m <= 0.0):
        raise ValueError(f"mass must be > 0 kg, got {mass!r}")
    return _out(m * p.gravity * np.sin(np.arctan(g)))


def rolling_resistance_force(grade, mass, rolling_resistance=None, params=None):
    """Rolling resistance f_r m g cos(theta) [N] (oracle only; the tires apply it)."""
    p = _params(params)
    g = _grade("grade", grade)
    m = finite_array("mass", mass)
    if np.any(m <= 0.0):
        raise ValueError(f"mass must be > 0 kg, got {mass!r}")
    f_r = default_rolling_resistance() if rolling_resistance is None else rolling_resistance
    f_r = scalar_in_range("rolling_resistance", f_r, 0.0, 0.1)
    return _out(f_r * m * p.gravity * np.cos(np.arctan(g)))


def coast_down_acceleration(speed, grade, mass, rolling_resistance=None, params=None, headwind=0.0):
    """Closed-form longitudinal acceleration of the coasting truck [m/s^2].

    a = -g (sin(theta) + f_r cos(theta)) - F_aero / m, i.e. on a downgrade (grade < 0)
    a = g (sin|theta| - f_r cos theta) - F_aero / m. No drive, brake or engine drag; the
    rotating inertia is not included (the vehicle tests divide by their own effective mass if
    they spin wheels up or down). The oracle for the vehicle's coast-down tests.
    """
    p = _params(params)
    m = finite_array("mass", mass)
    if np.any(m <= 0.0):
        raise ValueError(f"mass must be > 0 kg, got {mass!r}")
    f_grade = np.asarray(grade_force(grade, m, p))
    f_roll = np.asarray(rolling_resistance_force(grade, m, rolling_resistance, p))
    f_aero = np.asarray(aero_drag_force(speed, p, headwind))
    return _out(-(f_grade + f_roll + f_aero) / m)


def steady_descent_brake_power(
    speed, downgrade, mass, retarding_force=0.0, rolling_resistance=None, params=None
):
    """Power the friction brakes must absorb to hold ``speed`` on a descent [W].

    P_B = (m g sin(theta) - f_r m g cos(theta) - F_aero(v) - F_ret) v with theta =
    atan(downgrade), ``downgrade`` = -dz/ds > 0 and ``retarding_force`` [N] the engine-brake
    and retarder force at the tire contact (>= 0). This is GSRS's HP_B (FHWA-RD-81-185) in SI
    with our road loads. Clipped at 0: where the resistances alone hold or slow the truck the
    brakes absorb nothing.
    """
    v = finite_array("speed", speed, nonnegative=True)
    d = finite_array("downgrade", downgrade, nonnegative=True)
    if np.any(d > MAX_GRADE):
        raise ValueError(f"downgrade must be in [0, {MAX_GRADE:g}], got {downgrade!r}")
    f_ret = finite_array("retarding_force", retarding_force, nonnegative=True)
    p = _params(params)
    drive = -np.asarray(grade_force(-d, mass, p))  # [N] gravity pulling the truck downhill
    roll = np.asarray(rolling_resistance_force(-d, mass, rolling_resistance, p))  # [N]
    aero = np.asarray(aero_drag_force(v, p))  # [N]
    return _out(np.maximum((drive - roll - aero - f_ret) * v, 0.0))
