"""The simulation side of ``truckgym gsrs-compare``: the GSRS-like vehicle and one
constant-speed run down a constant-grade plane, read at every mark.

The vehicle is a preset (by default :data:`VEHICLE`) at the payload that gives GSRS's gross
weight (:func:`payload_for_weight`), its brakes' ambient air replaced by GSRS's
(:func:`vehicle_config`). A run (:func:`simulate`, one :class:`CompareCase`) starts at the top of
a :class:`~truckgym.envs.vehicle.ground.PlaneGround` at the target speed on the cruise rig
(:class:`~truckgym.eval.cruise_descent.CruiseRig`: gear held, straight ahead, exhaust brake
first, the drums for the rest) and records, at each distance from the top, the drums, the
energy books and the drums' convected and radiated heat; it ends when the speed leaves the
target band (:func:`held`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from truckgym.envs.validation import scalar_in_range
from truckgym.eval.cruise_descent import CruiseRig, bullet_world
from truckgym.eval.gsrs_model import LB, WEIGHT_MAX

VEHICLE = "tractor_semitrailer_6axle"  # GSRS-like: tractor-semitrailer, engine + exhaust brake
HOLD_START_M = 200.0  # [m] speed-holding statistics start here (the start's transient before)
SPEED_BAND_KMH = 2.0  # [km/h] a run ends ("speed not held") when it leaves target +- this


def payload_for_weight(vehicle: str = VEHICLE, weight_lb: float = 80000.0) -> float:
    """The payload fraction at which ``vehicle`` weighs ``weight_lb`` [lb] gross (the payload
    scales the rated payload mass; the rest of the vehicle is its curb mass)."""
    from truckgym.envs.vehicle.config import VehicleConfig

    w = scalar_in_range("weight_lb", weight_lb, 0.0, WEIGHT_MAX, lo_open=True)
    empty = VehicleConfig.coerce(vehicle, 0.0)
    curb, rated = empty.gross_mass, empty.rated_payload_mass  # [kg]
    f = (w * LB - curb) / rated
    if not 0.0 <= f <= 1.5:
        raise ValueError(
            f"weight_lb: {w:g} lb ({w * LB:.0f} kg) is outside {empty.name}'s "
            f"range {curb / LB:.0f}-{(curb + 1.5 * rated) / LB:.0f} lb (payload "
            f"0-1.5)"
        )
    return f


def vehicle_config(vehicle: str, payload: float, ambient_c: float):
    """``vehicle`` at ``payload`` with its brakes' ambient air at ``ambient_c`` [C] (the
    brakes' ``ambient_temperature``, validated by :class:`BrakeParams`)."""
    from truckgym.envs.vehicle.config import VehicleConfig

    cfg = VehicleConfig.coerce(vehicle, payload)
    brakes = dataclasses.replace(cfg.brakes, ambient_temperature=float(ambient_c))
    return dataclasses.replace(cfg, brakes=brakes)


@dataclass(frozen=True)
class CompareCase:
    """One constant-speed descent (picklable: the vehicle by name or TOML path).
    ``marks_m`` [m]: the distances from the top at which the drums and books are read."""

    vehicle: str
    payload: float
    grade: float
    speed_kmh: float
    marks_m: tuple[float, ...]
    initial_temperature_c: float
    ambient_temperature_c: float


def simulate(case: CompareCase) -> dict:
    """Drive ``case`` to its last mark; a record (drums, books, cooling) at every mark."""
    from truckgym.envs.vehicle.ground import PlaneGround

    cfg = vehicle_config(case.vehicle, case.payload, case.ambient_temperature_c)
    grade, v0 = float(case.grade), case.speed_kmh / 3.6  # [-], [m/s]
    marks = sorted(case.marks_m)
    t_wall = time.perf_counter()
    with bullet_world() as cid:
        rig = CruiseRig(
            cid,
            PlaneGround(grade),
            cfg,
            start=np.zeros(3),
            yaw=0.0,
            speed=v0,
            grade=grade,
            brake_temperature=case.initial_temperature_c,
        )
        veh, books, hz, dt = rig.vehicle, rig.books, rig.hz, rig.dt
        t_amb = cfg.brakes.ambient_temperature  # [C]
        n = veh.brakes.n
        n_max = round((2.0 * marks[-1] / v0 + 60.0) * hz)
        records, k, distance, excess = [], 0, 0.0, 0.0  # excess: int mean(T - T_amb) dt [K s]
        v_lo, v_hi, ctl, s, t_open, lateral = math.inf, 0.0, None, None, 0.0, 0.0
        outcome = "timeout"
        for i in range(n_max):
            if i % rig.k_drv == 0:
                ctl = rig.controls(v0, v0 if s is None else s.speed)
            s = veh.step(ctl)
            if i == 0:
                books.open(s)
                t_open = s.time
            else:
                books.add(s)
            if not math.isfinite(s.speed):
                outcome = "numerical"
                break
            excess += (float(np.sum(s.brake_temperature)) / n - t_amb) * dt
            distance += s.speed * dt  # [m] along the road from the top
            lateral = max(lateral, abs(float(s.position[1])))
            if distance >= HOLD_START_M:
                v_lo, v_hi = min(v_lo, s.speed), max(v_hi, s.speed)
                if abs(s.speed * 3.6 - case.speed_kmh) > SPEED_BAND_KMH:
                    outcome = "speed not held"  # the run is no longer the cell's descent
                    break
            while k < len(marks) and distance >= marks[k]:
                e = books.close()  # flushes the heat to the drums: they are read now
                br = veh.brakes
                records.append(
                    {
                        "mark_m": marks[k],
                        "distance_m": distance,
                        "time_s": s.time,
                        "books_time_s": s.time - t_open,
                        "speed_kmh": s.speed * 3.6,
                        "gear": int(s.gear),
                        "temperatures_c": br.temperature.tolist(),
                        "fade_min": float(np.min(br.fade_factor)),
                        "failed": bool(br.failed),
                        "convected_j": float(np.sum(br.heat_convected)),
                        "radiated_j": float(np.sum(br.heat_radiated)),
                        "heat_input_j": float(np.sum(br.heat_input)),
                        "excess_ks": excess,
                        "min_speed_kmh": v_lo * 3.6 if v_lo < math.inf else math.nan,
                        "max_speed_kmh": v_hi * 3.6 if v_hi > 0.0 else math.nan,
                        "max_lateral_m": lateral,
                        "energy": e,
                    }
                )
                k += 1
            if k == len(marks):
                outcome = "end"
                break
        return {
            "vehicle": cfg.name,
            "payload": cfg.payload,
            "gross_mass_kg": cfg.gross_mass,
            "grade": grade,
            "speed_kmh": case.speed_kmh,
            "outcome": outcome,
            "records": records,
            "wheels": list(cfg.wheels),
            "n_drums": n,
            "heat_capacity_j_k": n * cfg.brakes.heat_capacity,
            "ambient_c": t_amb,
            "initial_c": case.initial_temperature_c,
            "wall_time_s": time.perf_counter() - t_wall,
        }


def held(record: dict, speed_kmh: float) -> bool:
    """The speed stayed within ``SPEED_BAND_KMH`` of the target from ``HOLD_START_M`` up to
    this record (before it, the start's transient)."""
    lo, hi = record["min_speed_kmh"], record["max_speed_kmh"]
    return not (lo < speed_kmh - SPEED_BAND_KMH or hi > speed_kmh + SPEED_BAND_KMH)  # NaN: ok


__all__ = [
    "HOLD_START_M",
    "SPEED_BAND_KMH",
    "VEHICLE",
    "CompareCase",
    "held",
    "payload_for_weight",
    "simulate",
    "vehicle_config",
]
