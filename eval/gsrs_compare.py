"""Our brake thermal model against GSRS, side by side (``truckgym gsrs-compare``; issue 14,
section 2).

The full simulation (LuGre tires, drum brakes with heating, cooling and fade, driveline with
engine drag and exhaust brake, aerodynamic drag) drives a GSRS-like vehicle at constant speed
down constant-grade planes, and the drum temperatures at the bottom are set beside the GSRS
peer model's T_f (:mod:`truckgym.eval.gsrs`) for the same grade, length, speed and weight.

**The vehicle.** GSRS's design vehicle is an 80,000 lb five-axle tractor-semitrailer with
engine brake only, no retarder (``assets/eval/gsrs.toml`` ``max_weight``). Ours: the preset
``tractor_semitrailer_6axle`` (6 axles, 12 drums, 250 kW engine, motoring drag + on/off
exhaust brake, no retarder) at the payload fraction that makes its gross mass 80,000 lb
(36.287 t: :func:`payload_for_weight`). The drums start at GSRS's T_0 (150 F = 65.6 C) in
GSRS's ambient (90 F = 32.2 C), both from ``assets/eval/gsrs.toml``: the initial drum
temperature is :meth:`Vehicle.reset`'s ``brake_temperature``, the ambient is the brakes'
``BrakeParams.ambient_temperature`` replaced in the vehicle config (:func:`vehicle_config`);
every other parameter is the preset's own, from its sourced assets. Nothing is fitted to GSRS.

**The runs.** One run per (grade, speed): the truck starts at the top of a
:class:`~truckgym.envs.vehicle.ground.PlaneGround` of that grade at the target speed, the gear
held (``hold_gear``), straight ahead (no steering, as ``truckgym r13``'s plane runs), the
vehicle's cruise controller
(:class:`~truckgym.envs.vehicle.driver.SpeedController`) setting throttle, endurance lever and
service brake as the envs do (exhaust brake first, the drums for the rest). On a constant grade
from the top, the drums after a distance L are the bottom-of-grade drums of a descent of length
L with the same start, so one run to the longest length gives every length; the drums, the
energy books (:class:`~truckgym.eval.energy_books.EnergyBooks`) and the drums' convected and
radiated heat are read at each length (and every ``trace_m`` for the figure).

**The mechanisms.** Both models are, for the mean over drums, one lumped heat capacity C with a
cooling conductance G fed the brake power P: T(t) = T_0 + (T_inf - T_0 + P / G)(1 - exp(-G t /
C)). GSRS: P = HP_b = (W theta - F_drag) V / 375 - 63.3 hp, G = 1 / K2, C = 1 / (K1 K2) (so
G / C = K1). Ours, measured in the run over the same distance: P the drums' heat input, split
by the energy books into the grade's power (potential and kinetic energy released per second)
less aerodynamic drag, rolling resistance, tire slip, engine drag (motoring torque, gear losses,
clutch), exhaust brake and what the books do not hold (suspension dampers, integration); C =
the drums' sum of m c; G = (convected + radiated heat) / integral of sum(T_i - T_amb) dt, the
conductance the run actually had (convection h(v) A exactly, radiation as its secant). The
difference T_mean - T_GSRS is then taken apart (:func:`mechanisms`), in this order:

1. **power**, at GSRS's G and C: T is linear in P, so the power difference splits exactly into
   the grade term (our m g sin(atan theta) v and kinetic energy against W theta V), **drag**
   (our aero + rolling against F_drag V), **engine brake** (our engine drag + exhaust brake
   against 63.3 hp) and **other** (our tire slip and unbooked losses, which GSRS has not);
2. **heat capacity**: GSRS's C replaced by ours, at our P and GSRS's G;
3. **cooling law**: GSRS's G replaced by ours (our P and C);
4. **residual**: the simulated mean less that lumped model with all of our terms (radiation's
   non-linearity inside the secant, the on/off exhaust brake's and the controller's variation
   over the run).

The hottest drum adds the **spread** (hottest - mean): the drums take the brake power in
proportion to their torque (drive axles more), which a lumped brake has not. Each step's order
matters little (the table gives the steps); the chain closes exactly: T_GSRS + the terms =
T_mean.

Writes ``gsrs_compare.csv`` (a row per grade, speed and length: the temperatures, the terms of
both sides, the decomposition), ``gsrs_compare_trace.csv`` (every ``trace_m`` of every run),
``report.md`` and the figures ``gsrs_compare.png`` (temperatures against distance) and
``gsrs_compare_mechanisms.png`` (the decomposition at the longest length); ``--docs-img DIR``
also writes them there as ``eval_gsrs_compare*.png``.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from truckgym.envs.validation import scalar_in_range
from truckgym.eval import gsrs
from truckgym.eval import report as rp
from truckgym.eval.backend import BACKENDS, run_tasks

log = logging.getLogger(__name__)

VEHICLE = "tractor_semitrailer_6axle"  # GSRS-like: tractor-semitrailer, engine + exhaust brake
GRADES = (0.04, 0.06, 0.08)  # [-] across the issue's 4-8 % (--grades 0.04 0.05 ... for every 1 %)
SPEEDS_KMH = (30.0, 50.0, 70.0, 90.0)  # [km/h] the issue's 30-90 km/h
LENGTHS_KM = (2.0, 4.0, 6.0, 8.0, 10.0)  # [km] the issue's 2-10 km
TRACE_M = 100.0  # [m] the figure's sampling along the descent

GRADE_RANGE = (0.0, 0.15)  # [-] downgrades accepted (open at 0)
SPEED_RANGE_KMH = (10.0, 120.0)  # [km/h]
LENGTH_RANGE_KM = (0.05, 40.0)  # [km]
TRACE_RANGE_M = (10.0, 5000.0)  # [m]
HOLD_START_M = 200.0  # [m] speed-holding statistics start here (the start's transient before)
SPEED_BAND_KMH = 2.0  # [km/h] a run ends ("speed not held") when it leaves target +- this

# Unit conversions (definitions, not parameters)
LB = 0.45359237  # [kg] per pound (international avoirdupois pound)
MILE = 1609.344  # [m] per international mile
MPH = MILE / 3600.0  # [m/s] per mph
HP = 745.69987158227022  # [W] per mechanical horsepower (550 ft lbf/s)
HOUR = 3600.0  # [s]
F_PER_K = 1.8  # [degF] per kelvin of difference


def f_to_c(t_f: float) -> float:
    return (t_f - 32.0) / 1.8


def c_to_f(t_c: float) -> float:
    return t_c * 1.8 + 32.0


#: columns of gsrs_compare.csv
COLUMNS = (
    "vehicle",
    "payload",
    "gross_mass_kg",
    "weight_lb",
    "grade",
    "speed_kmh",
    "length_km",
    "speed_mph",
    "length_mi",
    "outcome",
    "mean_speed_kmh",
    "min_speed_kmh",
    "max_speed_kmh",
    "gear",
    "max_lateral_m",
    "t_gsrs_f",
    "t_mean_f",
    "t_max_f",
    "diff_mean_f",
    "diff_max_f",
    "t_gsrs_c",
    "t_mean_c",
    "t_max_c",
    "hottest_drum",
    "fade_min",
    "brake_failed",
    "p_grade_gsrs_kw",
    "p_drag_gsrs_kw",
    "p_engine_gsrs_kw",
    "p_brake_gsrs_kw",
    "p_grade_kw",
    "p_aero_kw",
    "p_rolling_kw",
    "p_tire_slip_kw",
    "p_engine_kw",
    "p_exhaust_kw",
    "p_other_kw",
    "p_brake_kw",
    "c_gsrs_kj_k",
    "c_kj_k",
    "g_gsrs_w_k",
    "g_conv_w_k",
    "g_rad_w_k",
    "g_w_k",
    "tau_gsrs_min",
    "tau_min",
    "dt_grade_f",
    "dt_drag_f",
    "dt_engine_f",
    "dt_other_f",
    "dt_power_f",
    "dt_capacity_f",
    "dt_cooling_f",
    "dt_residual_f",
    "dt_spread_f",
    "t_lumped_f",
    "wall_time_s",
)
TRACE_COLUMNS = (
    "grade",
    "speed_kmh",
    "distance_km",
    "time_s",
    "speed_kmh_now",
    "gear",
    "t_mean_f",
    "t_max_f",
    "t_gsrs_f",
)
#: the decomposition's terms, in order [F]
TERMS = (
    "dt_grade_f",
    "dt_drag_f",
    "dt_engine_f",
    "dt_other_f",
    "dt_capacity_f",
    "dt_cooling_f",
    "dt_residual_f",
)
TERM_LABELS = (
    "grade",
    "drag",
    "engine brake",
    "other losses",
    "heat capacity",
    "cooling law",
    "residual",
)


# ----------------------------------------------------------------------------- inputs
def _values(name: str, values, lo: float, hi: float, lo_open: bool = False) -> tuple[float, ...]:
    if isinstance(values, (int, float)) and not isinstance(values, bool):
        values = [values]
    try:
        items = list(values)
    except TypeError:
        raise ValueError(f"{name} must be a sequence of numbers, got {values!r}") from None
    if not items:
        raise ValueError(f"{name} must hold at least one value, got none")
    out = [scalar_in_range(f"{name}[{i}]", x, lo, hi, lo_open=lo_open) for i, x in enumerate(items)]
    if len(set(out)) != len(out):
        raise ValueError(f"{name} must not repeat a value, got {items!r}")
    return tuple(sorted(out))


def payload_for_weight(vehicle: str = VEHICLE, weight_lb: float = 80000.0) -> float:
    """The payload fraction at which ``vehicle`` weighs ``weight_lb`` [lb] gross (the payload
    scales the rated payload mass; the rest of the vehicle is its curb mass)."""
    from truckgym.envs.vehicle.config import VehicleConfig

    w = scalar_in_range("weight_lb", weight_lb, 0.0, gsrs.WEIGHT_MAX, lo_open=True)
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


# ----------------------------------------------------------------------------- simulation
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
    import pybullet as pb

    from truckgym.envs.episode import episode_params
    from truckgym.envs.vehicle.driver import SpeedController
    from truckgym.envs.vehicle.ground import PlaneGround
    from truckgym.envs.vehicle.params import G
    from truckgym.envs.vehicle.vehicle import Controls, Vehicle
    from truckgym.eval.energy_books import EnergyBooks

    cfg = vehicle_config(case.vehicle, case.payload, case.ambient_temperature_c)
    grade, v0 = float(case.grade), case.speed_kmh / 3.6  # [-], [m/s]
    marks = sorted(case.marks_m)
    t_wall = time.perf_counter()
    cid = pb.connect(pb.DIRECT)
    pb.setGravity(0.0, 0.0, -G, physicsClientId=cid)
    try:
        veh = Vehicle(cid, PlaneGround(grade), config=cfg)
        hz = round(1.0 / veh.dt)
        k_drv = max(1, round(hz / episode_params().driver_rate))
        dt, dt_drv = veh.dt, k_drv * veh.dt
        cruise = SpeedController(cfg.driver)
        veh.reset(
            np.zeros(3),
            0.0,
            v0,
            pitch=math.atan(grade),
            brake_temperature=case.initial_temperature_c,
        )
        books = EnergyBooks(veh, G)
        t_amb = cfg.brakes.ambient_temperature  # [C]
        n = veh.brakes.n
        n_max = round((2.0 * marks[-1] / v0 + 60.0) * hz)
        records, k, distance, excess = [], 0, 0.0, 0.0  # excess: int mean(T - T_amb) dt [K s]
        v_lo, v_hi, ctl, s, t_open, lateral = math.inf, 0.0, None, None, 0.0, 0.0
        outcome = "timeout"
        for i in range(n_max):
            if i % k_drv == 0:
                v = v0 if s is None else s.speed
                c = cruise.control(v0, v, dt_drv, grade=-grade)
                ctl = Controls(c.throttle, c.brake, c.retarder, 0.0, hold_gear=True)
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
    finally:
        pb.disconnect(physicsClientId=cid)


# ----------------------------------------------------------------------------- mechanisms
@dataclass(frozen=True)
class OurBalance:
    """Our side of one cell, over the descent (means over its time): powers [W], the drums'
    heat capacity [J/K] and cooling conductance [W/K] (all drums together)."""

    p_grade: float  # potential + kinetic energy released per second
    p_aero: float
    p_rolling: float
    p_tire_slip: float
    p_engine: float  # engine motoring drag, gear losses, clutch
    p_exhaust: float  # the endurance (exhaust) brake
    p_brake: float  # into the drums
    heat_capacity: float  # sum of m c
    g_convection: float  # convected heat / int sum(T - T_amb) dt
    g_radiation: float  # radiated heat / the same

    @property
    def p_other(self) -> float:
        """[W] what the books do not hold (suspension dampers, integration)."""
        return self.p_grade - (
            self.p_aero
            + self.p_rolling
            + self.p_tire_slip
            + self.p_engine
            + self.p_exhaust
            + self.p_brake
        )

    @property
    def conductance(self) -> float:
        return self.g_convection + self.g_radiation  # [W/K]


def lumped_temperature(
    t0_f: float, ambient_f: float, power_hp: float, g_hp_f: float, c_hph_f: float, hours: float
) -> float:
    """T_0 + (T_inf - T_0 + P / G)(1 - exp(-G t / C)) [F] (GSRS's form with K2 = 1 / G and
    K1 = G / C): ``power_hp`` [hp], ``g_hp_f`` [hp/F], ``c_hph_f`` [hp h/F], ``hours`` [h]."""
    return t0_f + (ambient_f - t0_f + power_hp / g_hp_f) * (
        1.0 - math.exp(-g_hp_f * hours / c_hph_f)
    )


def _hp(w: float) -> float:
    return w / HP


def _g_us(w_per_k: float) -> float:
    return w_per_k / HP / F_PER_K  # [W/K] -> [hp/F]


def _c_us(j_per_k: float) -> float:
    return j_per_k / (HP * HOUR * F_PER_K)  # [J/K] -> [hp h/F]


def gsrs_terms(
    grade: float,
    length_m: float,
    speed_kmh: float,
    weight_lb: float,
    constants: gsrs.GsrsConstants | None = None,
) -> dict:
    """GSRS's terms of one cell in its units: powers [hp], G = 1/K2 [hp/F], C = 1/(K1 K2)
    [hp h/F], the time L / V [h], K1 [1/h], K2 [F/hp]."""
    c = gsrs.default_constants() if constants is None else constants
    v = speed_kmh / 3.6 / MPH  # [mph]
    length_mi = length_m / MILE
    k1 = c.k1_factor * (c.k1_intercept + c.k1_slope * v)  # [1/h]
    k2 = 1.0 / (c.k2_intercept + c.k2_slope * v)  # [F/hp]
    f_drag = c.drag_constant + c.drag_quadratic * v**2  # [lb]
    p_grade = weight_lb * grade * v / c.power_conversion  # [hp]
    p_drag = f_drag * v / c.power_conversion  # [hp]
    p_engine = c.engine_brake_power  # [hp]
    return {
        "speed_mph": v,
        "length_mi": length_mi,
        "k1": k1,
        "k2": k2,
        "g": 1.0 / k2,
        "c": 1.0 / (k1 * k2),
        "hours": length_mi / v,
        "p_grade": p_grade,
        "p_drag": p_drag,
        "p_engine": p_engine,
        "p_brake": p_grade - p_drag - p_engine,
    }


def mechanisms(
    grade: float,
    length_m: float,
    speed_kmh: float,
    weight_lb: float,
    t0_f: float,
    ambient_f: float,
    ours: OurBalance,
    t_mean_f: float,
    t_max_f: float | None = None,
    constants: gsrs.GsrsConstants | None = None,
) -> dict:
    """Take T_mean - T_GSRS [F] apart by mechanism (see the module notes). Returns GSRS's T_f,
    the terms ``dt_*_f`` [F] (``dt_power_f`` their power part; ``dt_spread_f`` = hottest -
    mean when ``t_max_f`` is given), ``t_lumped_f`` (the lumped model with all our terms) and
    both sides' terms in SI (kW, kJ/K, W/K, min)."""
    gt = gsrs_terms(grade, length_m, speed_kmh, weight_lb, constants)
    hours, g_g, c_g = gt["hours"], gt["g"], gt["c"]
    t_gsrs = lumped_temperature(t0_f, ambient_f, gt["p_brake"], g_g, c_g, hours)
    k = (1.0 - math.exp(-g_g * hours / c_g)) / g_g  # [F/hp] dT/dP at GSRS's G and C
    dt_grade = k * (_hp(ours.p_grade) - gt["p_grade"])
    dt_drag = -k * (_hp(ours.p_aero + ours.p_rolling) - gt["p_drag"])
    dt_engine = -k * (_hp(ours.p_engine + ours.p_exhaust) - gt["p_engine"])
    dt_other = -k * _hp(ours.p_tire_slip + ours.p_other)
    p_b, c_o, g_o = _hp(ours.p_brake), _c_us(ours.heat_capacity), _g_us(ours.conductance)
    t_power = lumped_temperature(t0_f, ambient_f, p_b, g_g, c_g, hours)
    t_capacity = lumped_temperature(t0_f, ambient_f, p_b, g_g, c_o, hours)
    t_lumped = lumped_temperature(t0_f, ambient_f, p_b, g_o, c_o, hours)
    kw = HP / 1e3  # [kW] per hp
    out = {
        "t_gsrs_f": t_gsrs,
        "t_mean_f": t_mean_f,
        "diff_mean_f": t_mean_f - t_gsrs,
        "dt_grade_f": dt_grade,
        "dt_drag_f": dt_drag,
        "dt_engine_f": dt_engine,
        "dt_other_f": dt_other,
        "dt_power_f": t_power - t_gsrs,
        "dt_capacity_f": t_capacity - t_power,
        "dt_cooling_f": t_lumped - t_capacity,
        "dt_residual_f": t_mean_f - t_lumped,
        "t_lumped_f": t_lumped,
        "speed_mph": gt["speed_mph"],
        "length_mi": gt["length_mi"],
        "p_grade_gsrs_kw": gt["p_grade"] * kw,
        "p_drag_gsrs_kw": gt["p_drag"] * kw,
        "p_engine_gsrs_kw": gt["p_engine"] * kw,
        "p_brake_gsrs_kw": gt["p_brake"] * kw,
        "p_grade_kw": ours.p_grade / 1e3,
        "p_aero_kw": ours.p_aero / 1e3,
        "p_rolling_kw": ours.p_rolling / 1e3,
        "p_tire_slip_kw": ours.p_tire_slip / 1e3,
        "p_engine_kw": ours.p_engine / 1e3,
        "p_exhaust_kw": ours.p_exhaust / 1e3,
        "p_other_kw": ours.p_other / 1e3,
        "p_brake_kw": ours.p_brake / 1e3,
        "c_gsrs_kj_k": c_g * HP * HOUR * F_PER_K / 1e3,
        "c_kj_k": ours.heat_capacity / 1e3,
        "g_gsrs_w_k": g_g * HP * F_PER_K,
        "g_conv_w_k": ours.g_convection,
        "g_rad_w_k": ours.g_radiation,
        "g_w_k": ours.conductance,
        "tau_gsrs_min": 60.0 / gt["k1"],
        "tau_min": ours.heat_capacity / ours.conductance / 60,
    }
    if t_max_f is not None:
        out["t_max_f"] = t_max_f
        out["diff_max_f"] = t_max_f - t_gsrs
        out["dt_spread_f"] = t_max_f - t_mean_f
    return out


def balance(record: dict, heat_capacity: float) -> OurBalance:
    """:class:`OurBalance` from a :func:`simulate` record."""
    e, t = record["energy"], record["books_time_s"]
    excess = record["excess_ks"]
    return OurBalance(
        p_grade=e["released"] / t,
        p_aero=e["aero"] / t,
        p_rolling=e["rolling"] / t,
        p_tire_slip=e["tire_slip"] / t,
        p_engine=(e["engine"] + e["clutch"]) / t,
        p_exhaust=e["endurance"] / t,
        p_brake=e["service"] / t,
        heat_capacity=heat_capacity,
        g_convection=record["convected_j"] / excess,
        g_radiation=record["radiated_j"] / excess,
    )


def held(record: dict, speed_kmh: float) -> bool:
    """The speed stayed within ``SPEED_BAND_KMH`` of the target from ``HOLD_START_M`` up to
    this record (before it, the start's transient)."""
    lo, hi = record["min_speed_kmh"], record["max_speed_kmh"]
    return not (lo < speed_kmh - SPEED_BAND_KMH or hi > speed_kmh + SPEED_BAND_KMH)  # NaN: ok


def cell_rows(
    sim: dict,
    lengths_m,
    weight_lb: float,
    t0_f: float,
    ambient_f: float,
    constants: gsrs.GsrsConstants | None = None,
) -> list[dict]:
    """The table's rows of one run, one per length [m]."""
    by_mark = {r["mark_m"]: r for r in sim["records"]}
    rows = []
    for length in lengths_m:
        base = {
            "vehicle": sim["vehicle"],
            "payload": sim["payload"],
            "gross_mass_kg": sim["gross_mass_kg"],
            "weight_lb": weight_lb,
            "grade": sim["grade"],
            "speed_kmh": sim["speed_kmh"],
            "length_km": length / 1e3,
            "wall_time_s": sim["wall_time_s"],
        }
        r = by_mark.get(length)
        if r is None or not held(r, sim["speed_kmh"]):  # the run did not get there
            recs = sim["records"]
            lost = r is not None or (recs and not held(recs[-1], sim["speed_kmh"]))
            rows.append({**base, "outcome": "speed not held" if lost else sim["outcome"]})
            continue
        temps = np.asarray(r["temperatures_c"])
        t_mean_f, t_max_f = c_to_f(float(temps.mean())), c_to_f(float(temps.max()))
        m = mechanisms(
            sim["grade"],
            length,
            sim["speed_kmh"],
            weight_lb,
            t0_f,
            ambient_f,
            balance(r, sim["heat_capacity_j_k"]),
            t_mean_f,
            t_max_f,
            constants,
        )
        rows.append(
            {
                **base,
                **m,
                "outcome": "end",
                "mean_speed_kmh": r["distance_m"] / r["time_s"] * 3.6,
                "min_speed_kmh": r["min_speed_kmh"],
                "max_speed_kmh": r["max_speed_kmh"],
                "gear": r["gear"],
                "max_lateral_m": r.get("max_lateral_m", math.nan),
                "t_gsrs_c": f_to_c(m["t_gsrs_f"]),
                "t_mean_c": f_to_c(t_mean_f),
                "t_max_c": f_to_c(t_max_f),
                "hottest_drum": sim["wheels"][int(np.argmax(temps))],
                "fade_min": r["fade_min"],
                "brake_failed": "yes" if r["failed"] else "no",
            }
        )
    return rows


def trace_rows(
    sim: dict,
    weight_lb: float,
    t0_f: float,
    ambient_f: float,
    constants: gsrs.GsrsConstants | None = None,
) -> list[dict]:
    out = []
    for r in sim["records"]:
        if not held(r, sim["speed_kmh"]):
            break
        temps = np.asarray(r["temperatures_c"])
        t_g = gsrs.gsrs_segment_temperature(
            sim["grade"],
            r["mark_m"] / MILE,
            sim["speed_kmh"] / 3.6 / MPH,
            weight_lb,
            t0_f,
            ambient_f,
            constants,
        )
        out.append(
            {
                "grade": sim["grade"],
                "speed_kmh": sim["speed_kmh"],
                "distance_km": r["mark_m"] / 1e3,
                "time_s": r["time_s"],
                "speed_kmh_now": r["speed_kmh"],
                "gear": r["gear"],
                "t_mean_f": c_to_f(float(temps.mean())),
                "t_max_f": c_to_f(float(temps.max())),
                "t_gsrs_f": t_g,
            }
        )
    return out


# ----------------------------------------------------------------------------- report
def _f0(x) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.0f}"


def _signed(x) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:+.0f}"


def side_by_side(rows, lengths_km) -> str:
    """Per (grade, speed) and length: T_GSRS / our mean (difference) / our hottest
    (difference) [F]."""
    by = {(r["grade"], r["speed_kmh"], r["length_km"]): r for r in rows}
    cells = sorted({(r["grade"], r["speed_kmh"]) for r in rows})
    headers = ("grade", "speed [km/h]", *(f"L = {x:g} km" for x in lengths_km))
    body = []
    for g, v in cells:
        line = [f"{100 * g:g} %", f"{v:g}"]
        for x in lengths_km:
            r = by.get((g, v, x))
            if r is None or "t_mean_f" not in r:
                line.append("-" if r is None else r["outcome"])
                continue
            line.append(
                f"{_f0(r['t_gsrs_f'])} / {_f0(r['t_mean_f'])} "
                f"({_signed(r['diff_mean_f'])}) / {_f0(r['t_max_f'])} "
                f"({_signed(r['diff_max_f'])})"
            )
        body.append(line)
    return rp.md_table(headers, body)


def mechanism_table(rows, length_km: float | None = None) -> str:
    """The decomposition [F] and both sides' terms, per cell at ``length_km`` (default: every
    cell whose mean or hottest drum differs from GSRS by more than 30 F)."""
    sel = [
        r
        for r in rows
        if "t_mean_f" in r
        and (
            r["length_km"] == length_km
            if length_km is not None
            else max(abs(r["diff_mean_f"]), abs(r["diff_max_f"])) > 30.0
        )
    ]
    headers = (
        "grade",
        "speed [km/h]",
        "L [km]",
        "T_GSRS [F]",
        "T_mean - T_GSRS [F]",
        *TERM_LABELS,
        "spread (hottest - mean)",
        "P_b GSRS / ours [kW]",
        "engine brake GSRS / ours (engine + exhaust) [kW]",
        "drag GSRS / ours (aero + rolling) [kW]",
    )
    body = []
    for r in sel:
        body.append(
            (
                f"{100 * r['grade']:g} %",
                f"{r['speed_kmh']:g}",
                f"{r['length_km']:g}",
                _f0(r["t_gsrs_f"]),
                _signed(r["diff_mean_f"]),
                *(_signed(r[t]) for t in TERMS),
                _signed(r["dt_spread_f"]),
                f"{r['p_brake_gsrs_kw']:.0f} / {r['p_brake_kw']:.0f}",
                f"{r['p_engine_gsrs_kw']:.0f} / {r['p_engine_kw']:.0f} + {r['p_exhaust_kw']:.0f}",
                f"{r['p_drag_gsrs_kw']:.0f} / {r['p_aero_kw']:.0f} + {r['p_rolling_kw']:.0f}",
            )
        )
    return rp.md_table(headers, body)


def thermal_table(rows, length_km: float) -> str:
    """Heat capacity and cooling of both sides per speed (they do not depend on the grade in
    GSRS; ours at the hottest grade's run, the conductance depends on the temperature)."""
    sel = {}
    for r in rows:
        if "t_mean_f" in r and r["length_km"] == length_km:
            sel[r["speed_kmh"]] = r  # the last (steepest) grade wins
    headers = (
        "speed [km/h]",
        "C GSRS / ours [kJ/K]",
        "G GSRS / ours: convection + radiation [W/K]",
        "time constant C/G GSRS / ours [min]",
        "grade of our run",
    )
    body = [
        (
            f"{v:g}",
            f"{r['c_gsrs_kj_k']:.0f} / {r['c_kj_k']:.0f}",
            f"{r['g_gsrs_w_k']:.0f} / {r['g_conv_w_k']:.0f} + {r['g_rad_w_k']:.0f}",
            f"{r['tau_gsrs_min']:.1f} / {r['tau_min']:.1f}",
            f"{100 * r['grade']:g} %",
        )
        for v, r in sorted(sel.items())
    ]
    return rp.md_table(headers, body)


def markdown(rows, lengths_km, info: dict) -> str:
    long = max(lengths_km)
    parts = [
        "# Our brake thermal model against GSRS",
        "",
        f"`{info['vehicle']}` at {info['weight_lb']:g} lb ({info['gross_mass_kg']:.0f} kg, "
        f"payload {info['payload']:.4f}), drums from {info['t0_f']:g} F, ambient "
        f"{info['ambient_f']:g} F, constant speed on constant-grade planes, gear held, cruise "
        "controller (exhaust brake first, drums for the rest), no retarder. GSRS: "
        "`truckgym.eval.gsrs` at the same weight, T_0 and ambient, at the exact speed in mph "
        "(not rounded to whole mph).",
        "",
        "## Bottom-of-grade drum temperature [F]: GSRS / our mean (diff) / our hottest (diff)",
        "",
        side_by_side(rows, lengths_km),
        "",
        f"## Heat capacity and cooling (L = {long:g} km)",
        "",
        thermal_table(rows, long),
        "",
        f"## The difference by mechanism at L = {long:g} km [F]",
        "",
        "Power terms at GSRS's thermal constants (grade, drag, engine brake, other losses), "
        "then GSRS's heat capacity replaced by ours, then its cooling conductance; the residual "
        "is the simulation against the lumped model with all our terms.",
        "",
        mechanism_table(rows, long),
        "",
        "## Every cell differing by more than 30 F",
        "",
        mechanism_table(rows),
        "",
    ]
    return "\n".join(parts)


def figures(rows, traces, out_path: Path, lengths_km) -> list[Path]:
    """``gsrs_compare.png`` (T against distance per grade) and
    ``gsrs_compare_mechanisms.png`` (the decomposition at the longest length)."""
    plt = rp.pyplot()
    grades = sorted({r["grade"] for r in traces})
    speeds = sorted({r["speed_kmh"] for r in traces})
    ncol = min(3, len(grades))
    nrow = math.ceil(len(grades) / ncol)
    fig, axes = plt.subplots(
        nrow, ncol, figsize=(4.6 * ncol, 3.6 * nrow), squeeze=False, sharey=True
    )
    colors = plt.get_cmap("viridis")(np.linspace(0.0, 0.9, max(len(speeds), 1)))
    for ax, g in zip(axes.flat, grades, strict=False):
        for col, v in zip(colors, speeds, strict=True):
            tr = [r for r in traces if r["grade"] == g and r["speed_kmh"] == v]
            if not tr:
                continue
            x = [r["distance_km"] for r in tr]
            ax.plot(
                x, [r["t_mean_f"] for r in tr], color=col, lw=1.6, label=f"{v:g} km/h ours, mean"
            )
            ax.plot(
                x,
                [r["t_max_f"] for r in tr],
                color=col,
                lw=0.9,
                ls="--",
                label=f"{v:g} km/h ours, hottest",
            )
            ax.plot(
                x, [r["t_gsrs_f"] for r in tr], color=col, lw=1.2, ls=":", label=f"{v:g} km/h GSRS"
            )
        ax.axhline(500.0, color="0.5", lw=0.8)
        ax.set_title(f"{100 * g:g} % downgrade")
        ax.set_xlabel("distance from the top [km]")
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("brake temperature [F]")
    for ax in list(axes.flat)[len(grades) :]:
        ax.axis("off")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(
        handles,
        labels,
        loc="lower center",
        ncol=min(4, len(speeds)) * 1,
        fontsize=7,
        bbox_to_anchor=(0.5, -0.02 - 0.035 * len(speeds)),
    )
    fig.suptitle(
        "Drum temperature down constant grades: ours (mean solid, hottest dashed) and "
        "GSRS (dotted); grey: GSRS's 500 F limit",
        fontsize=9,
    )
    fig.tight_layout()
    paths = [rp.save(fig, out_path / "gsrs_compare.png")]

    long = max(lengths_km)
    sel = sorted(
        (r for r in rows if "t_mean_f" in r and r["length_km"] == long),
        key=lambda r: (r["grade"], r["speed_kmh"]),
    )
    fig, ax = plt.subplots(figsize=(max(6.0, 0.5 * len(sel) + 2.0), 4.2))
    idx = np.arange(len(sel))
    pos, neg = np.zeros(len(sel)), np.zeros(len(sel))
    cmap = plt.get_cmap("tab10")
    for j, (term, label) in enumerate(zip(TERMS, TERM_LABELS, strict=True)):
        vals = np.array([r[term] for r in sel])
        bottom = np.where(vals >= 0.0, pos, neg)
        ax.bar(idx, vals, 0.7, bottom=bottom, color=cmap(j), label=label)
        pos += np.maximum(vals, 0.0)
        neg += np.minimum(vals, 0.0)
    ax.plot(idx, [r["diff_mean_f"] for r in sel], "k_", ms=14, mew=2, label="T_mean - T_GSRS")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xticks(idx, [f"{100 * r['grade']:g}%\n{r['speed_kmh']:g}" for r in sel], fontsize=7)
    ax.set_xlabel("grade and speed [km/h]")
    ax.set_ylabel("contribution to T_mean - T_GSRS [F]")
    ax.set_title(f"Why our mean drum differs from GSRS, L = {long:g} km", fontsize=9)
    ax.legend(fontsize=7, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.2))
    ax.grid(axis="y", alpha=0.3)
    paths.append(rp.save(fig, out_path / "gsrs_compare_mechanisms.png"))
    return paths


def write_outputs(
    sims,
    lengths_m,
    info: dict,
    out_path: Path,
    img: Path | None = None,
    constants: gsrs.GsrsConstants | None = None,
) -> dict:
    """The rows, traces, CSVs, ``report.md`` and figures from :func:`simulate` results;
    ``info``: ``vehicle``, ``weight_lb``, ``gross_mass_kg``, ``payload``, ``t0_f``,
    ``ambient_f``. Returns the rows, traces and paths."""
    c = gsrs.default_constants() if constants is None else constants
    w, t0, amb = info["weight_lb"], info["t0_f"], info["ambient_f"]
    ls = tuple(x / 1e3 for x in lengths_m)
    rows, traces = [], []
    for sim in sims:
        if sim["outcome"] != "end":
            log.warning(
                "gsrs-compare: %g %% at %g km/h ended with %s",
                100 * sim["grade"],
                sim["speed_kmh"],
                sim["outcome"],
            )
        rows.extend(cell_rows(sim, lengths_m, w, t0, amb, c))
        traces.extend(trace_rows(sim, w, t0, amb, c))
    csv_path = rp.write_csv(out_path / "gsrs_compare.csv", rows, COLUMNS)
    trace_path = rp.write_csv(out_path / "gsrs_compare_trace.csv", traces, TRACE_COLUMNS)
    text = markdown(rows, ls, info)
    md_path = out_path / "report.md"
    md_path.write_text(text)
    figs = figures(rows, traces, out_path, ls)
    if img is not None:
        import shutil

        for p in figs:
            shutil.copyfile(p, img / f"eval_{p.name}")
    print(text, end="")
    return {
        "rows": rows,
        "traces": traces,
        "csv": csv_path,
        "trace_csv": trace_path,
        "report": md_path,
        "figures": figs,
    }


# ----------------------------------------------------------------------------- command
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--grades",
        type=float,
        nargs="+",
        default=None,
        help="downgrades as fractions (default 0.04 0.06 0.08)",
    )
    parser.add_argument(
        "--speeds", type=float, nargs="+", default=None, help="speeds [km/h] (default 30 50 70 90)"
    )
    parser.add_argument(
        "--lengths-km",
        type=float,
        nargs="+",
        default=None,
        help="descent lengths [km], read off one run each (default 2 4 6 8 10)",
    )
    parser.add_argument(
        "--vehicle", default=VEHICLE, help=f"preset name or vehicle TOML (default {VEHICLE})"
    )
    parser.add_argument(
        "--weight-lb",
        type=float,
        default=None,
        help="gross weight [lb] (default GSRS's design vehicle, 80000)",
    )
    parser.add_argument(
        "--t0-f",
        type=float,
        default=None,
        help="drum temperature at the top [F] (default GSRS's 150)",
    )
    parser.add_argument(
        "--ambient-f", type=float, default=None, help="ambient air [F] (default GSRS's 90)"
    )
    parser.add_argument(
        "--trace-m",
        type=float,
        default=TRACE_M,
        help=f"figure sampling along the descent [m] (default {TRACE_M:g})",
    )
    parser.add_argument("--out", default="out/gsrs-compare", help="output directory")
    parser.add_argument(
        "--docs-img",
        default=None,
        help="also write the figures to this directory (e.g. docs/img) as eval_gsrs_compare*.png",
    )
    parser.add_argument(
        "--jobs", type=int, default=None, help="local worker processes (default: the CPUs)"
    )
    parser.add_argument("--backend", default="local", choices=BACKENDS, help="local or ray")
    parser.add_argument("--address", default=None, help="Ray cluster address")


def run(
    *,
    grades=None,
    speeds=None,
    lengths_km=None,
    vehicle: str = VEHICLE,
    weight_lb: float | None = None,
    t0_f: float | None = None,
    ambient_f: float | None = None,
    trace_m: float = TRACE_M,
    out: str = "out/gsrs-compare",
    docs_img: str | None = None,
    jobs: int | None = None,
    backend: str = "local",
    address: str | None = None,
) -> dict:
    """Run the grid, write the CSVs, ``report.md`` and the figures to ``out``. Returns the
    rows, the traces, the simulations and the paths."""
    c = gsrs.default_constants()
    gs = _values("grades", GRADES if grades is None else grades, *GRADE_RANGE, lo_open=True)
    vs = _values("speeds", SPEEDS_KMH if speeds is None else speeds, *SPEED_RANGE_KMH)
    ls = _values("lengths_km", LENGTHS_KM if lengths_km is None else lengths_km, *LENGTH_RANGE_KM)
    trace = scalar_in_range("trace_m", trace_m, *TRACE_RANGE_M)
    w = c.max_weight if weight_lb is None else weight_lb
    payload = payload_for_weight(vehicle, w)
    t0 = (
        c.initial_temperature
        if t0_f is None
        else scalar_in_range("t0_f", t0_f, c_to_f(-50.0), c_to_f(1000.0))
    )
    amb = (
        c.ambient_temperature
        if ambient_f is None
        else scalar_in_range("ambient_f", ambient_f, c_to_f(-50.0), c_to_f(60.0))
    )
    cfg = vehicle_config(vehicle, payload, f_to_c(amb))  # a bad vehicle fails before any run
    out_path = rp.out_dir(out)
    img = None if docs_img is None else rp.out_dir(docs_img)
    lengths_m = tuple(1e3 * x for x in ls)
    n_trace = math.floor(lengths_m[-1] / trace + 1e-9)
    marks = tuple(sorted(set(lengths_m) | {trace * (j + 1) for j in range(n_trace)}))
    cases = [
        CompareCase(vehicle, payload, g, v, marks, f_to_c(t0), f_to_c(amb)) for g in gs for v in vs
    ]
    log.info(
        "gsrs-compare: %s at %g lb (%.0f kg, payload %.4f); %d runs of %g km",
        cfg.name,
        w,
        cfg.gross_mass,
        payload,
        len(cases),
        ls[-1],
    )
    t_start = time.perf_counter()
    sims = run_tasks(
        simulate, cases, backend=backend, jobs=jobs, address=address, desc="GSRS comparison runs"
    )
    info = {
        "vehicle": cfg.name,
        "weight_lb": w,
        "gross_mass_kg": cfg.gross_mass,
        "payload": payload,
        "t0_f": t0,
        "ambient_f": amb,
    }
    res = write_outputs(sims, lengths_m, info, out_path, img, c)
    wall = time.perf_counter() - t_start
    log.info(
        "gsrs-compare: %d cells in %.0f s wall; wrote %s, %s, %s and %d figures",
        len(res["rows"]),
        wall,
        res["csv"],
        res["trace_csv"],
        res["report"],
        len(res["figures"]),
    )
    return {**res, "simulations": sims, "wall_time_s": wall}


__all__ = [
    "COLUMNS",
    "CompareCase",
    "OurBalance",
    "add_arguments",
    "balance",
    "cell_rows",
    "gsrs_terms",
    "held",
    "lumped_temperature",
    "mechanisms",
    "payload_for_weight",
    "run",
    "simulate",
    "vehicle_config",
    "write_outputs",
]


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
