"""Driving-safety metrics: load transfer, body and wheel kinematics, tire-force and brake
statistics (the seed paper's Figs. 25-36 judge safety by tire forces, aligning torque, sideslip
and roll).

Conventions (ISO 8855 vehicle axes: x forward, y left, z up; angles in rad, right-handed):

* roll angle phi > 0 lowers the right side; in a steady left turn (yaw rate r > 0, lateral
  acceleration a_y > 0) the body rolls to the right (phi > 0) and load moves to the right wheels;
* load transfer ratio LTR = (Fz_right - Fz_left) / (Fz_right + Fz_left): > 0 in a left turn,
  |LTR| = 1 when one side's wheels leave the road, 0 for an axle that carries no load at all;
* wheel order [front-left, front-right, middle-left, middle-right, rear-left, rear-right]
  (:data:`WHEELS`), i.e. (left, right) pairs per axle, front to rear (:data:`AXLES`);
* slip angle alpha = atan2(v_y, v_x) of the hub velocity in wheel axes, the angle from the
  wheel heading to the hub velocity (as in ``truckgym.envs.tires``); vehicle sideslip beta is the
  same angle for the body velocity at the centre of gravity;
* longitudinal slip kappa = (omega r - v_x) / max(|omega r|, |v_x|), > 0 when driving, -1 for a
  locked wheel, +1 for a wheel spinning at standstill, 0 at rest: bounded and finite at any
  speed, equal to SAE traction slip when driving and to minus the braking slip when braking.

Pure functions work on whole runs (arrays over time); :class:`SafetyAccumulator` gives the same
summary online, one physics step at a time. The parts: :mod:`~truckgym.envs.metrics.dynamics`
(the pure functions), :mod:`~truckgym.envs.metrics.safety_results` (thresholds and result
records), :mod:`~truckgym.envs.metrics.accumulator` (the accumulator); this module gathers
them and holds the batch :func:`summarize`.
"""

from __future__ import annotations

import numpy as np

from truckgym.envs.metrics.accumulator import SafetyAccumulator
from truckgym.envs.metrics.dynamics import (
    AXLES,
    WHEELS,
    axle_load_transfer,
    lateral_acceleration,
    lateral_offset,
    load_transfer_ratio,
    longitudinal_slip,
    sideslip_angle,
    slip_angle,
    vehicle_load_transfer,
)
from truckgym.envs.metrics.safety_results import (
    BrakeTemperatureStats,
    SafetyParams,
    SafetySummary,
    TireForceStats,
    safety_params,
)
from truckgym.envs.validation import finite_array

__all__ = [
    "AXLES",
    "WHEELS",
    "BrakeTemperatureStats",
    "SafetyAccumulator",
    "SafetyParams",
    "SafetySummary",
    "TireForceStats",
    "axle_load_transfer",
    "lateral_acceleration",
    "lateral_offset",
    "load_transfer_ratio",
    "longitudinal_slip",
    "safety_params",
    "sideslip_angle",
    "slip_angle",
    "summarize",
    "tire_force_statistics",
    "vehicle_load_transfer",
]


def tire_force_statistics(fx, fy, fz, mz) -> TireForceStats:
    """r.m.s. and peak |.| per wheel of F_x, F_y, F_z [N] and M_z [N m] over a run; each input
    has shape (n, n_wheels)."""
    arrays = [finite_array(k, v) for k, v in (("fx", fx), ("fy", fy), ("fz", fz), ("mz", mz))]
    if len({a.shape for a in arrays}) != 1 or arrays[0].ndim != 2:
        raise ValueError(
            f"fx, fy, fz, mz must have the same shape (n, n_wheels), got "
            f"{[a.shape for a in arrays]}"
        )
    n = arrays[0].shape[0]

    def tup(a):
        return tuple(float(x) for x in a)

    if n == 0:
        z = tup(np.zeros(arrays[0].shape[1]))
        return TireForceStats(z, z, z, z, z, z, z, z, z)
    if np.any(arrays[2] < 0.0):
        raise ValueError(f"fz must be >= 0 (normal load, N), got min {arrays[2].min()!r}")
    return TireForceStats(
        *(tup(np.sqrt(np.sum(a * a, axis=0) / n)) for a in arrays),
        *(tup(np.max(np.abs(a), axis=0)) for a in arrays),
        min_fz=tup(arrays[2].min(axis=0)),
    )


def summarize(
    dt,
    *,
    fx,
    fy,
    fz,
    mz,
    slip,
    slip_angle,
    roll,
    sideslip,
    lateral_acceleration,
    yaw_rate,
    lateral_offset=None,
    brake_temperature=None,
    brake_temperature_limit: float | None = None,
    wheel_roll=None,
) -> SafetySummary:
    """Safety metrics of a whole run sampled every ``dt`` [s]: per-wheel arrays (n, n_wheels),
    body quantities (n,), optional lateral offset (n,), brake temperatures (n, n_brakes) and
    wheel roll angles (n, n_wheels) (units as in :meth:`SafetyAccumulator.update`)."""
    fx_arr = np.asarray(fx, dtype=float)
    if fx_arr.ndim != 2:
        raise ValueError(f"fx must have shape (n, n_wheels), got {fx_arr.shape}")
    bt = None if brake_temperature is None else np.asarray(brake_temperature, dtype=float)
    if bt is not None and bt.ndim != 2:
        raise ValueError(f"brake_temperature must have shape (n, n_brakes), got {bt.shape}")
    acc = SafetyAccumulator(
        dt,
        n_wheels=fx_arr.shape[1],
        track_lateral_offset=lateral_offset is not None,
        n_brakes=0 if bt is None else bt.shape[1],
        brake_temperature_limit=brake_temperature_limit,
        track_wheel_roll=wheel_roll is not None,
    )
    acc.update_chunk(
        fx=fx_arr,
        fy=fy,
        fz=fz,
        mz=mz,
        slip=slip,
        slip_angle=slip_angle,
        roll=roll,
        sideslip=sideslip,
        lateral_acceleration=lateral_acceleration,
        yaw_rate=yaw_rate,
        lateral_offset=lateral_offset,
        brake_temperature=bt,
        wheel_roll=wheel_roll,
    )
    return acc.summary()
