"""Descent planning on our brake model, and the GSRS brake-temperature variant with our road
loads.

* :func:`descent_temperatures` and :func:`safe_descent_speed`: the drum temperatures at the
  bottom of a constant-speed descent with our thermal model (:mod:`truckgym.envs.vehicle.brakes`)
  and the driveline's long-downgrade engine braking and endurance brake, and the largest speed
  that keeps them under a limit (GSRS's definition applied to our model);
* :func:`gsrs_bottom_temperature` and :func:`gsrs_safe_descent_speed`: "GSRS thermal model with
  our road loads", the FHWA brake-temperature exponential with the constants of
  ``brakes.toml [gsrs]`` and the truck's own road loads, kept to compare the thermal models
  alone. The GSRS program's own form, in its own units, is :mod:`truckgym.eval.gsrs`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from truckgym.envs.params import (
    check_fields_finite,
    check_nonnegative,
    check_positive,
    from_asset,
    unit,
)
from truckgym.envs.validation import finite_array, scalar_in_range
from truckgym.envs.vehicle.brakes import (
    BrakeParams,
    _default_brakes,
    _f_to_c,
    thermal_step,
)
from truckgym.envs.vehicle.resistance import MAX_GRADE, RoadLoadParams, steady_descent_brake_power

# GSRS's units (conversions, not parameters)
_MPH = 0.44704  # [m/s] per mph
_MILE = 1609.344  # [m] per mile
_HP = 745.69987  # [W] per mechanical horsepower
_HOUR = 3600.0  # [s]

__all__ = [
    "GsrsParams",
    "descent_temperatures",
    "gsrs_bottom_temperature",
    "gsrs_safe_descent_speed",
    "safe_descent_speed",
    "vehicle_descent_temperatures",
    "vehicle_driveline",
]


@dataclass(frozen=True)
class GsrsParams:
    """GSRS brake-temperature model constants in the publication's US units."""

    k1_intercept: float = field(metadata=unit("1/h", "K1 = a + b V"))
    k1_slope: float = field(metadata=unit("1/(h mph)", "K1 slope"))
    k2_intercept: float = field(metadata=unit("hp/degF", "1/K2 = c + d V"))
    k2_slope: float = field(metadata=unit("hp/(degF mph)", "1/K2 slope"))
    ambient_temperature: float = field(metadata=unit("degF", "T0"))
    initial_temperature: float = field(metadata=unit("degF", "Ti at the top"))
    engine_brake_power: float = field(metadata=unit("hp", "retarding power"))
    temperature_limit: float = field(metadata=unit("degF", "brake limit"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_positive(self, "k1_intercept", "k2_intercept")
        check_nonnegative(self, "k1_slope", "k2_slope", "engine_brake_power")

    @classmethod
    def from_asset(cls, name: str = "vehicle/brakes.toml", **overrides) -> GsrsParams:
        return from_asset(cls, name, table="gsrs", **overrides)


@lru_cache(maxsize=1)
def _default_gsrs() -> GsrsParams:
    return GsrsParams.from_asset()


# ------------------------------------------------------------------------ model functions


# ------------------------------------------------------------------------------ descents
def _descent_inputs(downgrade, length, mass):
    d = scalar_in_range("downgrade", downgrade, 0.0, MAX_GRADE)
    length_m = scalar_in_range("length", length, 0.0, 1e5, lo_open=True)
    m = scalar_in_range("mass", mass, 0.0, 1e5, lo_open=True)
    return d, length_m, m


def gsrs_bottom_temperature(
    downgrade: float,
    length: float,
    speed,
    mass: float,
    gsrs: GsrsParams | None = None,
    road: RoadLoadParams | None = None,
    rolling_resistance: float | None = None,
):
    """GSRS brake temperature at the bottom of a constant-speed descent [C].

    T(x) = Ti + (T0 + K2 HP_B - Ti) (1 - exp(-K1 x / V)) in GSRS units (F, hp, mph, miles,
    hours) with K1 = a + b V, K2 = 1 / (c + d V) and HP_B the brake horsepower at constant
    speed after the GSRS engine brake (73 hp). This is the exponential approach from Ti at
    the top to T_inf = T0 + K2 HP_B; reference-data.md writes the bracket as
    (Ti - T0 + K2 HP_B) with T0 outside, which does not start at Ti at x = 0 and is taken to
    be a transcription slip. HP_B uses *our* road loads (aero drag, f_r = 0.015) rather than
    GSRS's drag polynomial, so that a comparison isolates the thermal models.
    ``speed`` [m/s] may be an array.
    """
    d, length_m, m = _descent_inputs(downgrade, length, mass)
    g = _default_gsrs() if gsrs is None else gsrs
    v = finite_array("speed", speed)
    if np.any(v <= 0.0):
        raise ValueError(f"speed must be > 0 m/s, got {speed!r}")
    p_b = np.asarray(
        steady_descent_brake_power(
            v, d, m, g.engine_brake_power * _HP / v, rolling_resistance, road
        )
    )  # [W]
    v_mph = v / _MPH
    k1 = g.k1_intercept + g.k1_slope * v_mph  # [1/h]
    k2 = 1.0 / (g.k2_intercept + g.k2_slope * v_mph)  # [F/hp]
    hours = (length_m / _MILE) / v_mph  # [h]
    t_f = g.initial_temperature + (
        g.ambient_temperature + k2 * p_b / _HP - g.initial_temperature
    ) * (1.0 - np.exp(-k1 * hours))
    t_c = _f_to_c(t_f)
    return float(t_c) if t_c.ndim == 0 else t_c


def descent_temperatures(
    downgrade: float,
    length: float,
    speed,
    mass: float,
    *,
    retarding_force=None,
    retarder: float = 0.0,
    initial_temperature: float = 20.0,
    ambient_temperature: float | None = None,
    brakes: BrakeParams | None = None,
    driveline=None,
    road: RoadLoadParams | None = None,
    rolling_resistance: float | None = None,
    steps: int = 400,
    brake_torques=None,
    low_gear: bool = False,
) -> np.ndarray:
    """Drum temperatures [C] at the bottom of a constant-speed descent, with our model.

    The brakes absorb :func:`~truckgym.envs.vehicle.resistance.steady_descent_brake_power`,
    shared among the wheels in proportion to their full-pedal torque (the pedal's split at
    equal wheel spin). ``retarding_force`` [N] is the engine-brake + retarder force at the
    tires; by default the driveline's long-downgrade gear choice
    (:meth:`Driveline.max_retarding_force` with retarder fill ``retarder``; ``low_gear``: in
    the lowest gear the overspeed limit admits, the held "down" request). The descent
    time L / v is integrated in ``steps`` exact-convection steps, vectorised over ``speed``
    [m/s] (scalar -> (w,), array (n,) -> (n, w)). ``brake_torques`` [N m] per wheel position
    (``VehicleConfig.brake_torques``) sets the split and the drum count w; by default the rigid
    truck's six drums of ``brakes``.
    """
    d, length_m, m = _descent_inputs(downgrade, length, mass)
    p = _default_brakes() if brakes is None else brakes
    t_amb = p.ambient_temperature if ambient_temperature is None else ambient_temperature
    t_amb = scalar_in_range("ambient_temperature", t_amb, -50.0, 60.0)
    t0 = scalar_in_range("initial_temperature", initial_temperature, -50.0, 1000.0)
    if isinstance(steps, bool) or int(steps) != steps or steps < 1:
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    v = finite_array("speed", speed)
    scalar = v.ndim == 0
    v = np.atleast_1d(v)
    if v.ndim != 1 or np.any(v <= 0.0) or np.any(v > 60.0):
        raise ValueError(f"speed must be in (0, 60] m/s (scalar or 1-D), got {speed!r}")
    if retarding_force is None:
        if driveline is None:
            driveline = _default_driveline()
        f_ret = np.array(
            [driveline.max_retarding_force(float(x), retarder, low_gear=low_gear)[0] for x in v]
        )
    elif low_gear:
        raise ValueError(
            "low_gear sets the gear of the default retarding force: not with retarding_force"
        )
    else:
        f_ret = np.broadcast_to(
            finite_array("retarding_force", retarding_force, nonnegative=True), v.shape
        )
    p_total = np.asarray(steady_descent_brake_power(v, d, m, f_ret, rolling_resistance, road))
    torques = (
        p.max_torque
        if brake_torques is None
        else finite_array("brake_torques", brake_torques, nonnegative=True)
    )
    share = torques / torques.sum()  # (w,)
    power = p_total[:, None] * share[None, :]  # [W] (n, w)
    dt = (length_m / v / steps)[:, None]  # [s] (n, 1)
    temp = np.full_like(power, t0)
    speed_col = v[:, None]
    for _ in range(int(steps)):
        temp = thermal_step(temp, power, speed_col, dt, p, t_amb)[0]
    return temp[0] if scalar else temp


def vehicle_driveline(config):
    """The :class:`~truckgym.envs.vehicle.driveline.Driveline` of a vehicle config, on the
    loaded rolling radius the Vehicle gives it (the mean over the wheels of r0 - F_z / (3 k))."""
    from truckgym.envs.vehicle.driveline import Driveline

    body = config.body
    tires = np.repeat(np.array(body.tires_per_wheel, dtype=float), 2)
    k_wheel = body.tire_vertical[0] * tires  # [N/m]
    radius = float(np.mean(body.wheel_radius_unloaded - body.static_wheel_loads / k_wheel / 3))
    return Driveline(config.driveline, wheel_radius=radius, endurance=config.endurance)


def vehicle_descent_temperatures(
    config,
    downgrade: float,
    length: float,
    speed,
    *,
    retarder: float = 1.0,
    initial_temperature: float | None = None,
    steps: int = 400,
    low_gear: bool = False,
) -> np.ndarray:
    """:func:`descent_temperatures` for a vehicle (a
    :class:`~truckgym.envs.vehicle.config.VehicleConfig`): its gross mass, drums and their
    torque split, driveline and endurance brake (lever ``retarder``; 1 = fully on, what the
    cruise controller does once braking is needed), road loads; drums from
    ``initial_temperature`` [C] (default the brakes' ambient); ``low_gear`` as there. Returns
    [C] per drum."""
    driveline = vehicle_driveline(config)
    t0 = config.brakes.ambient_temperature if initial_temperature is None else initial_temperature
    return descent_temperatures(
        downgrade,
        length,
        speed,
        config.gross_mass,
        retarder=retarder,
        initial_temperature=t0,
        brakes=config.brakes,
        driveline=driveline,
        road=config.road_loads,
        steps=steps,
        brake_torques=config.brake_torques,
        low_gear=low_gear,
    )


@lru_cache(maxsize=1)
def _default_driveline():
    from truckgym.envs.vehicle.driveline import Driveline

    return Driveline()


def _scan_safe_speed(temp_fn, limit, v_lo, v_hi, resolution, conservative):
    """Safe speed from a grid scan refined by bisection to 1 mm/s [m/s].

    conservative: the largest speed below the first unsafe grid speed (every scanned speed up
    to it is safe); otherwise the largest safe grid speed (GSRS's wording).
    """
    n = max(2, math.ceil((v_hi - v_lo) / resolution) + 1)
    grid = np.linspace(v_lo, v_hi, n)
    ok = temp_fn(grid) <= limit
    if conservative:
        bad = np.nonzero(~ok)[0]
        k = n - 1 if bad.size == 0 else int(bad[0]) - 1
    else:
        good = np.nonzero(ok)[0]
        k = -1 if good.size == 0 else int(good[-1])
    if k < 0:
        return 0.0
    if k == n - 1:
        return float(v_hi)
    lo, hi = grid[k], grid[k + 1]
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        if temp_fn(np.array([mid]))[0] > limit:
            hi = mid
        else:
            lo = mid
    return float(lo)


def _speed_range(speed_range):
    lo, hi = speed_range
    lo = scalar_in_range("speed_range[0]", lo, 0.0, 60.0, lo_open=True)
    hi = scalar_in_range("speed_range[1]", hi, lo, 60.0, lo_open=True)
    return lo, hi


def safe_descent_speed(
    downgrade: float,
    length: float,
    mass: float,
    *,
    temperature_limit: float | None = None,
    retarder: float = 0.0,
    initial_temperature: float | None = None,
    ambient_temperature: float | None = None,
    speed_range: tuple[float, float] = (5.0 / 3.6, 100.0 / 3.6),
    resolution: float = 0.5 / 3.6,
    conservative: bool = True,
    brakes: BrakeParams | None = None,
    driveline=None,
    road: RoadLoadParams | None = None,
    rolling_resistance: float | None = None,
    brake_torques=None,
    low_gear: bool = False,
) -> float:
    """Maximum constant descent speed [m/s] keeping the hottest drum at or below the limit.

    GSRS's definition applied to our model (:func:`descent_temperatures` with the
    driveline's hold-gear engine braking, or with ``low_gear`` the lowest gear the overspeed
    limit admits, and retarder fill ``retarder``). Defaults follow
    GSRS: limit 260 C (metrics/safety.toml), drums at Ti = 150 F (65.6 C) at the top, ambient
    T0 = 90 F (32.2 C). The speeds in ``speed_range`` [m/s] are scanned every ``resolution``
    and refined by bisection to 1 mm/s. The bottom temperature is not monotonic in speed
    (each gear step changes the engine braking; aero drag grows and the descent gets shorter
    at high speed), so two answers exist: ``conservative=True`` (default) returns the largest
    speed below the first unsafe scanned speed, so that *every* scanned speed up to it is
    safe (what a "stay below" controller needs); ``conservative=False`` returns GSRS's
    "largest V whose bottom temperature stays within the limit", which may have unsafe
    speeds below it. Returns ``speed_range[1]`` if it qualifies and 0.0 if nothing does.
    Brake temperature only: rollover, curves and sight distance are other limits.
    """
    d, length_m, m = _descent_inputs(downgrade, length, mass)
    g = _default_gsrs()
    if temperature_limit is None:
        from truckgym.envs.metrics.safety import safety_params

        temperature_limit = safety_params().brake_temperature_limit
    limit = scalar_in_range("temperature_limit", temperature_limit, 0.0, 1000.0, lo_open=True)
    t0 = _f_to_c(g.initial_temperature) if initial_temperature is None else initial_temperature
    t_amb = _f_to_c(g.ambient_temperature) if ambient_temperature is None else ambient_temperature
    lo, hi = _speed_range(speed_range)
    res = scalar_in_range("resolution", resolution, 0.0, 10.0, lo_open=True)

    def temps(v):
        t = descent_temperatures(
            d,
            length_m,
            v,
            m,
            retarder=retarder,
            initial_temperature=t0,
            ambient_temperature=t_amb,
            brakes=brakes,
            driveline=driveline,
            road=road,
            rolling_resistance=rolling_resistance,
            brake_torques=brake_torques,
            low_gear=low_gear,
        )
        return t.max(axis=1)

    return _scan_safe_speed(temps, limit, lo, hi, res, conservative)


def gsrs_safe_descent_speed(
    downgrade: float,
    length: float,
    mass: float,
    *,
    gsrs: GsrsParams | None = None,
    speed_range: tuple[float, float] = (5.0 / 3.6, 100.0 / 3.6),
    resolution: float = 0.5 / 3.6,
    conservative: bool = True,
    road: RoadLoadParams | None = None,
    rolling_resistance: float | None = None,
) -> float:
    """The GSRS maximum safe descent speed [m/s] (its model, limit and engine brake; our road
    loads); ``conservative`` as in :func:`safe_descent_speed`."""
    d, length_m, m = _descent_inputs(downgrade, length, mass)
    g = _default_gsrs() if gsrs is None else gsrs
    lo, hi = _speed_range(speed_range)
    res = scalar_in_range("resolution", resolution, 0.0, 10.0, lo_open=True)
    limit = _f_to_c(g.temperature_limit)

    def temps(v):
        return np.atleast_1d(
            gsrs_bottom_temperature(d, length_m, v, m, g, road, rolling_resistance)
        )

    return _scan_safe_speed(temps, limit, lo, hi, res, conservative)
