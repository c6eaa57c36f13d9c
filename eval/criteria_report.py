"""The slope table's criteria part: the maximum slope per criterion and combined, the criterion
that binds, the JTG D20 and GSRS values beside them, the brake-limited descent length, and the
criteria map (a heat map of each cell's tightest margin, with the failing criteria named).

The rule per criterion is the slope table's (:func:`truckgym.eval.tables.max_slope`): the
steepest grid slope at which the criterion passes for every seed, every gentler slope passing
too. "Combined" needs every criterion to pass. A criterion *binds* at a speed when its maximum
slope is the lowest of all (:func:`truckgym.eval.criteria.binding`); when none binds on the
grid, the report gives each criterion's margin at the steepest slope instead, which says how
far the physics is from binding there.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from truckgym.envs.vehicle.descent import vehicle_driveline
from truckgym.eval import report as rp
from truckgym.eval import tables
from truckgym.eval.criteria import CRITERIA, binding, default_limits

#: the one-letter marks of the criteria map
MARK = {"comfort": "C", "brake": "B", "runaway": "R", "stop": "S", "stability": "T"}
#: the margins' units (``Verdict.unit``)
UNITS = {"comfort": "m/s²", "brake": "C", "runaway": "km/h", "stop": "m", "stability": "-"}
LB = 0.45359237  # [kg per lb]


def judged(rows: list[dict]) -> tuple[str, ...]:
    """The criteria the cells were judged by (their ``*_ok`` is not None)."""
    return tuple(c for c in CRITERIA if rows and rows[0].get(f"{c}_ok") is not None)


def criteria_max_slopes(rows: list[dict], slopes, speeds) -> dict[float, dict]:
    """Per speed: ``{criterion: MaxSlope, ..., "combined": MaxSlope}``."""
    cell = {(r["slope_pct"], r["speed_kmh"]): r for r in rows}
    names = judged(rows)
    out = {}
    for v in speeds:
        per = {}
        for c in names:
            per[c] = tables.max_slope(list(slopes), [bool(cell[(s, v)][f"{c}_ok"]) for s in slopes])
        per["combined"] = tables.max_slope(
            list(slopes), [all(bool(cell[(s, v)][f"{c}_ok"]) for c in names) for s in slopes]
        )
        out[v] = per
    return out


def tightest(row: dict) -> tuple[str, float]:
    """The criterion with the smallest relative margin (margin / limit) in a cell, and it."""
    lim = default_limits()
    scale = {
        "comfort": None,
        "brake": lim.brake_temperature,
        "runaway": lim.speed_hold,
        "stop": None,
        "stability": lim.ltr,
    }
    best, rel = "", math.inf
    for c in CRITERIA:
        m = row.get(f"{c}_margin", math.nan)
        if row.get(f"{c}_ok") is None or m is None or math.isnan(m):
            continue
        if c == "comfort":
            ref = m + row["a_v"]  # the limit
        elif c == "stop":
            ref = row.get("sight_distance_m", math.nan)
        else:
            ref = scale[c]
        r = m / ref if ref and not math.isnan(ref) else math.nan
        if not math.isnan(r) and r < rel:
            best, rel = c, r
    return best, rel


def _gsrs_speed(slope_pct: float, length_m: float, mass_kg: float) -> float:
    """GSRS's highest safe speed [km/h] for one constant grade at the vehicle's weight."""
    from truckgym.eval.gsrs_table import weight_specific_speed

    return weight_specific_speed(slope_pct / 100.0, length_m, mass_kg)


def section(rows: list[dict], cfg) -> list[str]:
    """The report's criteria section (Markdown lines)."""
    names = judged(rows)
    if not names:
        return []
    ms = criteria_max_slopes(rows, cfg.slopes, cfg.speeds)
    jtg = {r.design_speed: r.max_grade_pct for r in tables.jtg_limits()[0]}
    lim = default_limits()
    L = ["## Criteria: which one binds", ""]
    L += [
        "Each run is judged by every criterion (`truckgym.eval.criteria`, limits in "
        "`assets/eval/criteria.toml` with their sources): **comfort** seat a_v below the "
        f"rule's limit; **brake** hottest drum below {lim.brake_temperature:g} C (GSRS's 500 F, "
        "where our linings start to fade) and no brake failure; **runaway** never more than "
        f"{lim.speed_hold:g} km/h over the cell's speed; **stop** the emergency stop near the "
        "bottom (full service brake, ABS "
        f"{'on' if getattr(cfg, 'anti_lock', True) else 'off'}, hot brakes as the descent left "
        "them, starting one JTG sight distance before the descent's end) within JTG D20's truck "
        "stopping sight distance (its values are unverified: `assets/envs/emergency_stop.toml`); "
        f"**stability** no wheel lift (|LTR| < {lim.ltr:g}), no rollover or lane departure. "
        "The maximum slope per criterion follows the rule above; *combined* needs all of them; "
        "the *binding* criterion has the lowest maximum slope.",
        "",
    ]
    head = ["speed [km/h]", *names, "combined", "binding", "JTG D20 max grade [%]"]
    body = []
    for v in cfg.speeds:
        per = ms[v]
        b = binding({c: per[c] for c in names})
        body.append(
            (
                f"{v:g}",
                *(per[c].text() for c in names),
                per["combined"].text(),
                ", ".join(b) if b else "none on the grid",
                f"{jtg[v]:g}" if v in jtg else "-",
            )
        )
    L += [rp.md_table(head, body), ""]

    cell = {(r["slope_pct"], r["speed_kmh"]): r for r in rows}
    free = [v for v in cfg.speeds if not binding({c: ms[v][c] for c in names})]
    if free:
        top = max(cfg.slopes)
        L.append(
            f"Where no criterion binds on the grid, the margins at the steepest slope "
            f"({top:g} %) say how far each is from binding:"
        )
        L.append("")
        L.append(
            rp.md_table(
                ["speed [km/h]", *(f"{c} [{UNITS[c]}]" for c in names)],
                [
                    (f"{v:g}", *(f"{cell[(top, v)][f'{c}_margin']:.3g}" for c in names))
                    for v in free
                ],
            )
        )
        L.append("")

    L += [
        "Per cell, the failing criteria (or, when all pass, the tightest one and its margin "
        "relative to its limit):",
        "",
    ]
    L += [_grid_table(rows, cfg, _verdict_text), ""]

    L += _heat_part(rows, cfg)
    L += _length_part(rows, cfg)
    L += _gsrs_part(rows, cfg, ms)
    return L


def _grid_table(rows, cfg, text, note: str = "") -> str:
    """A slope x speed Markdown table of ``text(row, slope_pct, speed_kmh)`` per cell."""
    cell = {(r["slope_pct"], r["speed_kmh"]): r for r in rows}
    body = [[f"{s:g}", *(text(cell[(s, v)], s, v) for v in cfg.speeds)] for s in cfg.slopes]
    return rp.md_table([f"slope [%] \\ speed [km/h]{note}", *(f"{v:g}" for v in cfg.speeds)], body)


def _verdict_text(r: dict, s: float, v: float) -> str:
    """The failing criteria of a cell, or the tightest one and its relative margin."""
    if r["failed_criteria"]:
        return "✗ " + ", ".join(r["failed_criteria"].split(";"))
    c, rel = tightest(r)
    return f"{c} {rel:+.0%}" if c else "-"


def _heat_text(r: dict, s: float, v: float) -> str:
    """A cell's hottest drum, full run / reduced model [C]."""
    red = r.get("reduced_model_temperature_c", math.nan)
    return "-" if math.isnan(red) else f"{r['max_brake_temperature_c']:.0f} / {red:.0f}"


def _heat_part(rows, cfg) -> list[str]:
    """The full run's hottest drum against the reduced heat balance over the same descent."""
    from truckgym.envs.vehicle.resistance import steady_descent_brake_power

    cell = {(r["slope_pct"], r["speed_kmh"]): r for r in rows}
    diffs = [
        r["max_brake_temperature_c"] - r["reduced_model_temperature_c"]
        for r in rows
        if not math.isnan(r.get("reduced_model_temperature_c", math.nan))
    ]
    if not diffs:
        return []
    worst_d = max(diffs, key=abs)
    L = [
        "### The heat balance behind the brake criterion",
        "",
        "Hottest drum at the bottom (before the emergency stop): the full run against the "
        "reduced model (`truckgym.envs.vehicle.descent.vehicle_descent_temperatures`: the "
        "brakes absorb (m g sin θ - rolling - aero - endurance brake) v, split by the drums' "
        "torques, with our drums' convection and radiation over the descent time L / v, from the "
        "drums' temperature at the top). "
        f"Largest difference {worst_d:+.1f} C over {len(diffs)} cells; "
        + (
            "within 15 C on every cell."
            if max(abs(d) for d in diffs) <= 15.0
            else "more than 15 C on some cells: the full run's service brake does not take a "
            "steady share (the cruise controller's PI loop, the endurance brake's on/off, the gear "
            "changes), and the lead-in's heat is only in the start temperature."
        ),
        "",
    ]
    cfgv = cfg.vehicle_config
    L += [_grid_table(rows, cfg, _heat_text, "  (full / reduced [C])"), ""]
    # why the speed matters at a fixed grade: the brakes' power and the time to shed it
    s_mid = cfg.slopes[len(cfg.slopes) // 2]
    length = float(np.mean([cell[(s_mid, v)]["descent_length_m"] for v in cfg.speeds]))
    parts = []
    for v in cfg.speeds:
        vm = v / 3.6
        p_b = float(
            steady_descent_brake_power(
                vm, s_mid / 100.0, cfgv.gross_mass, _retarding(cfgv, vm), None, cfgv.road_loads
            )
        )
        parts.append(
            f"{v:g} km/h: {p_b / 1e3:.0f} kW for {length / vm:.0f} s "
            f"({p_b * length / vm / 1e6:.1f} MJ)"
        )
    L += [
        f"At {s_mid:g} % over {length:.0f} m the brakes must take "
        + "; ".join(parts)
        + ". The energy per descent, (m g sin θ - drag - endurance brake) L, falls as speed "
        "raises the aerodynamic drag and the engine's braking with its speed; the cooling "
        "time L / v falls too. Which wins sets whether the hottest drum rises or falls with "
        "speed at a fixed grade.",
        "",
    ]
    return L


def _retarding(config, speed: float) -> float:
    """[N] the endurance brake and engine drag at the tires at ``speed`` [m/s] (fully on)."""
    return float(vehicle_driveline(config).max_retarding_force(speed, 1.0)[0])


def _length_part(rows, cfg) -> list[str]:
    """The brake-limited descent length per grade and speed, beside JTG's grade-length limit."""
    L = [
        "### Longest descent before the brakes reach their limit",
        "",
        f"How far down the descent the hottest drum reached {default_limits().brake_temperature:g}"
        " C in each run (≥ the descent's length when it never did), beside JTG D20's maximum "
        "grade-section length for that grade at the design speed equal to the cell's speed. "
        "JTG's grade-length limits come from uphill truck performance (the speed a loaded truck "
        "keeps climbing), not from brakes: the downhill length here is new information, not a "
        "match to chase.",
        "",
    ]
    return [*L, _grid_table(rows, cfg, _length_text), ""]


def _length_text(r: dict, s: float, v: float) -> str:
    """A cell's brake-limited length [m] and JTG's grade-length limit at its slope and speed."""
    from truckgym.envs.roads.design import DesignLimits

    d = r["brake_limit_distance_m"]
    ours = f"{d:.0f}" if not math.isnan(d) else f"≥ {r['descent_length_m']:.0f}"
    try:
        j = DesignLimits.for_speed(v).max_grade_length(s / 100.0)
        jt = "no limit" if math.isinf(j) else f"{j:.0f}"
    except ValueError:
        jt = "above max grade"
    return f"{ours} (JTG {jt})"


def _gsrs_part(rows, cfg, ms) -> list[str]:
    """GSRS's weight-specific speed for each grade's descent at the vehicle's weight, beside the
    highest grid speed at which all our criteria pass there."""
    mass = cfg.vehicle_config.gross_mass  # [kg]
    cell = {(r["slope_pct"], r["speed_kmh"]): r for r in rows}
    L = [
        "### GSRS's weight-specific speed for the same descents",
        "",
        f"GSRS (`truckgym.eval.gsrs`, the Wyoming DOT program's form) for one constant grade of "
        f"the descent's length at the vehicle's weight ({mass / 1000:.1f} t = "
        f"{mass / LB:,.0f} lb): the highest whole speed whose T_f + T_e stays at 500 F. Ours: "
        "the highest grid speed at which every criterion passed (and every slower one).",
        "",
    ]
    body = []
    for s in cfg.slopes:
        length = float(np.mean([cell[(s, v)]["descent_length_m"] for v in cfg.speeds]))
        ok = [
            v
            for v in cfg.speeds
            if not cell[(s, v)]["failed_criteria"] and cell[(s, v)]["outcome"] == "completed"
        ]
        best = None
        for v in cfg.speeds:  # the highest speed with every slower grid speed passing too
            if v not in ok:
                break
            best = v
        ours = (
            "< " + f"{cfg.speeds[0]:g}"
            if best is None
            else (f"≥ {best:g}" if best == cfg.speeds[-1] else f"{best:g}")
        )
        body.append((f"{s:g}", f"{length:.0f}", ours, f"{_gsrs_speed(s, length, mass):.0f}"))
    table = rp.md_table(["slope [%]", "descent [m]", "ours [km/h]", "GSRS [km/h]"], body)
    return [*L, table, ""]


def criteria_map(path: Path, rows, cfg, title: str) -> Path:
    """Slope x speed map of each cell's tightest relative margin; failing cells show the
    failing criteria's marks (C comfort, B brake, R runaway, S stop, T stability)."""
    plt = rp.pyplot()
    cell = {(r["slope_pct"], r["speed_kmh"]): r for r in rows}
    z = np.full((len(cfg.slopes), len(cfg.speeds)), np.nan)
    for i, s in enumerate(cfg.slopes):
        for j, v in enumerate(cfg.speeds):
            z[i, j] = tightest(cell[(s, v)])[1]
    fig, ax = plt.subplots(figsize=(1.4 + 0.95 * len(cfg.speeds), 1.4 + 0.55 * len(cfg.slopes)))
    im = ax.imshow(
        np.clip(z, -1.0, 1.0), origin="lower", aspect="auto", cmap="RdYlGn", vmin=-1.0, vmax=1.0
    )
    fig.colorbar(im, ax=ax).set_label("tightest margin / its limit")
    for i, s in enumerate(cfg.slopes):
        for j, v in enumerate(cfg.speeds):
            r = cell[(s, v)]
            if r["failed_criteria"]:
                text = "✗ " + "".join(MARK[c] for c in r["failed_criteria"].split(";"))
            else:
                c, _ = tightest(r)
                text = MARK.get(c, "-").lower()
            ax.text(j, i, text, ha="center", va="center", fontsize=8, zorder=3)
    ax.set_xticks(range(len(cfg.speeds)), [f"{v:g}" for v in cfg.speeds])
    ax.set_yticks(range(len(cfg.slopes)), [f"{s:g}" for s in cfg.slopes])
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("slope [%]")
    ax.set_title(
        f"{title}\n✗ failed: C comfort, B brake, R runaway, S stop, T stability; "
        "lower case: the tightest passing",
        fontsize=8,
    )
    return rp.save(fig, path)


__all__ = ["MARK", "criteria_map", "criteria_max_slopes", "judged", "section", "tightest"]
