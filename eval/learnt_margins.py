"""The policy's own margins on the long-downgrade world and the criterion its choice tracks.

Each policy run is judged by the evaluator's criteria (:func:`truckgym.eval.criteria.judge`,
the slope table's verdicts and margins, limit - value): **comfort** seat a_v against the
comfort limit [m/s^2] (the drive down, the emergency stop's own step excluded, as in the slope
table), **brake** the hottest drum against 260 C [C], and **stop** the emergency stop's
distance to spare within JTG's truck stopping sight distance [m] (only when the runs had the
stop). Over a grade's seeds a criterion keeps its worst seed's verdict
(:func:`~truckgym.eval.criteria.worst`).

**The rule "tracks".** Margins in different units compare as relative margins, margin / limit
(:attr:`~truckgym.eval.criteria.Verdict.relative_margin`: 1 = nothing used, 0 = at the limit).
The policy's choice on a grade *tracks* the criterion with the smallest positive relative
margin; every other criterion within ``tolerance`` (default :data:`TRACK_TOLERANCE`, 0.05, i.e.
5 % of its limit) of that smallest one is named too (``brake+comfort``). A criterion with a
relative margin <= 0 was exceeded (column ``exceeded``), not tracked; ``none`` when no margin is
positive. The smallest positive relative margin is given beside it (``tracks_rel_margin``): a
large one (say 0.5) means no criterion is near binding and the choice is set by something
else (travel time, the reward's comfort terms).
"""

from __future__ import annotations

import math

import numpy as np

from truckgym.eval.criteria import Verdict, judge, worst

#: the criteria the policy's runs are judged by ("stop" only with the emergency stop)
MARGIN_CRITERIA = ("comfort", "brake", "stop")
#: [-] relative margins this close to the smallest positive one are tracked too
TRACK_TOLERANCE = 0.05
#: the margin columns of a run and of a grade
MARGIN_COLUMNS = tuple(f"{c}_{k}" for c in MARGIN_CRITERIA for k in ("ok", "margin", "rel_margin"))


def verdicts(run: dict, comfort_limit: float, stop: bool) -> dict[str, Verdict]:
    """The verdicts of one policy run (a run row: ``reason``, ``a_v``,
    ``max_brake_temperature_c`` and, with ``stop``, ``stop_overrun_m`` and
    ``sight_distance_m``)."""
    names = MARGIN_CRITERIA if stop else MARGIN_CRITERIA[:2]
    return judge(run, names, comfort_limit)


def margin_columns(vs: dict[str, Verdict]) -> dict:
    """``<criterion>_ok``, ``_margin`` and ``_rel_margin`` of the verdicts (None / NaN for a
    criterion not judged)."""
    out = {}
    for c in MARGIN_CRITERIA:
        v = vs.get(c)
        out[f"{c}_ok"] = None if v is None else v.ok
        out[f"{c}_margin"] = math.nan if v is None else v.margin
        out[f"{c}_rel_margin"] = math.nan if v is None else v.relative_margin
    return out


def tracks(rel_margins: dict[str, float], tolerance: float = TRACK_TOLERANCE) -> dict:
    """The rule of the module notes on relative margins ``{criterion: margin / limit}`` (NaN:
    not judged): ``tracks`` (names joined by ``+``, smallest first, or ``none``),
    ``tracks_rel_margin`` (the smallest positive one, NaN for none) and ``exceeded`` (the
    criteria at or beyond their limit, ``;``-joined)."""
    if not (math.isfinite(tolerance) and tolerance >= 0.0):
        raise ValueError(f"tracks_tolerance must be a finite number >= 0, got {tolerance!r}")
    finite = {c: r for c, r in rel_margins.items() if r is not None and math.isfinite(r)}
    positive = sorted((r, c) for c, r in finite.items() if r > 0.0)
    exceeded = ";".join(c for c in MARGIN_CRITERIA if c in finite and finite[c] <= 0.0)
    if not positive:
        return {"tracks": "none", "tracks_rel_margin": math.nan, "exceeded": exceeded}
    best = positive[0][0]
    names = [c for r, c in positive if r <= best + tolerance]
    return {"tracks": "+".join(names), "tracks_rel_margin": best, "exceeded": exceeded}


def _q(values, p: float) -> float:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    return float(np.percentile(v, p)) if v.size else math.nan


def grade_row(runs: list[dict], *, comfort_limit: float, stop: bool, tolerance: float) -> dict:
    """One grade of one vehicle and payload from its seeds' runs: the settled speed (median,
    interquartile range), the median of the runs' held gears, the endurance-brake use (means),
    the failure rate, the worst seed's margin per criterion and the criterion tracked."""
    first = runs[0]
    per = {}
    for r in runs:
        for c, v in verdicts(r, comfort_limit, stop).items():
            per.setdefault(c, []).append(v)
    vs = {c: worst(v) for c, v in per.items()}
    margins = margin_columns(vs)
    rel = {c: margins[f"{c}_rel_margin"] for c in MARGIN_CRITERIA}
    speeds = [r["settled_speed_kmh"] for r in runs]
    return {
        **{k: first[k] for k in ("vehicle", "payload", "gross_mass_t", "slope_pct")},
        "descent_length_m": first["descent_length_m"],
        "n_seeds": len(runs),
        "failure_rate": sum(r["outcome"] != "completed" for r in runs) / len(runs),
        "settled_median_kmh": _q(speeds, 50),
        "settled_p25_kmh": _q(speeds, 25),
        "settled_p75_kmh": _q(speeds, 75),
        "gear_median": _q([r["settled_gear"] for r in runs], 50),
        "endurance_level": _q([r["endurance_level"] for r in runs], 50),
        "endurance_power_kw": _q([r["endurance_power_kw"] for r in runs], 50),
        "endurance_capacity_kw": first["endurance_capacity_kw"],
        "max_brake_temperature_c": max(r["max_brake_temperature_c"] for r in runs),
        "a_v": _q([r["a_v"] for r in runs], 50),
        **margins,
        **tracks(rel, tolerance),
    }


__all__ = [
    "MARGIN_COLUMNS",
    "MARGIN_CRITERIA",
    "TRACK_TOLERANCE",
    "grade_row",
    "margin_columns",
    "tracks",
    "verdicts",
]
