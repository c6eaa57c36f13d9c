"""The GSRS-term decomposition of ``truckgym gsrs-compare``: why our mean drum temperature
differs from GSRS's T_f, by mechanism, and the table's rows of each run.

Both models are, for the mean over drums, one lumped heat capacity C with a cooling
conductance G fed the brake power P: T(t) = T_0 + (T_inf - T_0 + P / G)(1 - exp(-G t / C))
(:func:`lumped_temperature`). GSRS's P, G and C are :func:`gsrs_terms`; ours, measured over the
run, an :class:`OurBalance` (:func:`balance` of a record of
:func:`truckgym.eval.gsrs_compare_sim.simulate`). :func:`mechanisms` takes T_mean - T_GSRS
apart in the order of :data:`TERMS`: the power terms at GSRS's G and C (grade, drag, engine
brake, other losses), then GSRS's heat capacity replaced by ours, then its cooling
conductance, and the residual against the simulation; the chain closes exactly. The method is
set out in :mod:`truckgym.eval.gsrs_compare`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from truckgym.eval.gsrs_compare_sim import held
from truckgym.eval.gsrs_model import (
    F_PER_K,
    HOUR,
    HP,
    MILE,
    MPH,
    GsrsConstants,
    c_to_f,
    default_constants,
    f_to_c,
    gsrs_segment_temperature,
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
    constants: GsrsConstants | None = None,
) -> dict:
    """GSRS's terms of one cell in its units: powers [hp], G = 1/K2 [hp/F], C = 1/(K1 K2)
    [hp h/F], the time L / V [h], K1 [1/h], K2 [F/hp]."""
    c = default_constants() if constants is None else constants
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
    constants: GsrsConstants | None = None,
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


def cell_rows(
    sim: dict,
    lengths_m,
    weight_lb: float,
    t0_f: float,
    ambient_f: float,
    constants: GsrsConstants | None = None,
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
    constants: GsrsConstants | None = None,
) -> list[dict]:
    out = []
    for r in sim["records"]:
        if not held(r, sim["speed_kmh"]):
            break
        temps = np.asarray(r["temperatures_c"])
        t_g = gsrs_segment_temperature(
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


__all__ = [
    "TERMS",
    "TERM_LABELS",
    "OurBalance",
    "balance",
    "cell_rows",
    "gsrs_terms",
    "lumped_temperature",
    "mechanisms",
    "trace_rows",
]
