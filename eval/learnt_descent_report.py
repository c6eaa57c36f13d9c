"""The report of the long-downgrade learnt limits (:mod:`truckgym.eval.learnt_descent`):
``report.md`` (per vehicle and payload, a row per grade: the speed and gear the policy holds,
its endurance-brake use, the constant-speed limit, GSRS, JTG D20, its margins and the criterion
it tracks; per vehicle, a summary of what it tracks) and the figure ``learnt_descent.png``
(speed against grade, one colour per vehicle and payload).
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

from truckgym.eval import report as rp
from truckgym.eval import tables
from truckgym.eval.learnt_margins import MARGIN_CRITERIA

#: [km/h] "within this below the limit" of the per-vehicle summary (the issue's 10 km/h)
NEAR_LIMIT = 10.0


def _lines(rows: list[dict]) -> dict[tuple, list[dict]]:
    out: dict[tuple, list[dict]] = {}
    for r in rows:
        out.setdefault((r["vehicle"], r["payload"]), []).append(r)
    return out


def plot_descent(path: Path, rows: list[dict], t) -> Path:
    """``learnt_descent.png``: speed against grade, one colour per vehicle and payload: the
    policy's median settled speed solid, the constant-speed limit dashed (open triangles: the
    sweep's fastest speed passed, the limit may be higher; dash-dotted the automatic gear's,
    where a low-gear sweep gives a faster one), GSRS dotted; JTG D20's design speed
    at its maximum grade as black steps."""
    plt = rp.pyplot()
    fig, ax = plt.subplots(figsize=(6.8, 4.6))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, ((vehicle, payload), rs) in enumerate(_lines(rows).items()):
        c = colours[i % len(colours)]
        s = [r["slope_pct"] for r in rs]
        name = vehicle if len(t.payloads) == 1 else f"{vehicle} @ {payload:g}"
        ax.plot(s, [r["settled_median_kmh"] for r in rs], "o-", color=c, label=f"{name}: policy")
        lim = [r["limit_kmh"] if r["limit_bound"] in ("=", ">=") else math.nan for r in rs]
        if any(math.isfinite(v) for v in lim):
            ax.plot(s, lim, "--", color=c, label=f"{name}: constant-speed limit")
            top = [(x, v) for x, v, r in zip(s, lim, rs, strict=True) if r["limit_bound"] == ">="]
            if top:
                ax.plot(*zip(*top, strict=True), "^", color=c, mfc="none", ms=6)
        on_grid = ("=", ">=")
        auto = [
            r["limit_auto_kmh"] if r.get("limit_auto_bound") in on_grid else math.nan for r in rs
        ]
        if any(r.get("limit_gear") == "low" for r in rs) and any(math.isfinite(v) for v in auto):
            ax.plot(s, auto, "-.", color=c, lw=0.9, label=f"{name}: limit in the auto gear")
        ax.plot(s, [r["gsrs_kmh"] for r in rs], ":", color=c, lw=1.6, label=f"{name}: GSRS")
    jtg_rows, _ = tables.jtg_limits()
    grades = [j.max_grade_pct for j in jtg_rows]
    speeds = [j.design_speed for j in jtg_rows]
    ax.step(grades, speeds, "k-", where="pre", lw=1.0, label="JTG D20: design speed for the grade")
    ax.plot(grades, speeds, "ks", ms=3)
    ax.set_xlabel("grade [%]")
    ax.set_ylabel("speed [km/h]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=2)
    ax.set_title(
        f"Speed held on a {t.height_difference:g} m descent: policy, limit, GSRS, JTG", fontsize=9
    )
    return rp.save(fig, path)


def _margin_text(r: dict, c: str) -> str:
    m, rel = r[f"{c}_margin"], r[f"{c}_rel_margin"]
    if not math.isfinite(m):
        return "-"
    digits = 2 if c == "comfort" else 0
    return f"{m:.{digits}f} ({rel:+.0%})"


def _bounded(value: float, bound: str) -> str:
    """A limit with its bound (``60``, ``≥ 90``, ``< 20``); empty without one."""
    if not bound:
        return ""
    v = f"{value:g}"
    return v if bound == "=" else f"≥ {v}" if bound == ">=" else f"< {v}"


def _limit_text(r: dict) -> str:
    text = _bounded(r["limit_kmh"], r["limit_bound"])
    if not text:
        return "-"
    notes = [r["limit_binding"].replace(";", ", ")] if r["limit_binding"] else []
    if r.get("limit_gear") == "low":
        auto = _bounded(r.get("limit_auto_kmh", math.nan), r.get("limit_auto_bound", ""))
        notes.append("low gear" + (f"; auto gear {auto}" if auto else ""))
    return text + (f" ({'; '.join(notes)})" if notes else "")


def _table(rs: list[dict], stop: bool) -> str:
    crit = MARGIN_CRITERIA if stop else MARGIN_CRITERIA[:2]
    head = [
        "grade [%]",
        "descent [m]",
        "settled speed [km/h] (IQR)",
        "gear",
        "endurance brake: level, kW",
        "limit [km/h] (binding)",
        "policy - limit",
        "GSRS [km/h]",
        "JTG [km/h]",
        *(f"{c} margin" for c in crit),
        "tracks",
        "failed",
    ]
    body = [
        [
            f"{r['slope_pct']:g}",
            f"{r['descent_length_m']:.0f}",
            f"{rp.fmt(r['settled_median_kmh'], 1)} "
            f"({rp.fmt(r['settled_p25_kmh'], 1)}-{rp.fmt(r['settled_p75_kmh'], 1)})",
            rp.fmt(r["gear_median"], 1),
            f"{rp.fmt(r['endurance_level'], 2)}, {rp.fmt(r['endurance_power_kw'], 0)} "
            f"of {r['endurance_capacity_kw']:.0f}",
            _limit_text(r),
            rp.fmt(r["policy_minus_limit_kmh"], 1),
            rp.fmt(r["gsrs_kmh"], 1),
            rp.fmt(r["jtg_kmh"], 0),
            *(_margin_text(r, c) for c in crit),
            r["tracks"] + (f" (✗ {r['exceeded'].replace(';', ', ')})" if r["exceeded"] else ""),
            f"{100 * r['failure_rate']:.0f} %",
        ]
        for r in rs
    ]
    return rp.md_table(head, body)


def summary(rs: list[dict]) -> str:
    """One vehicle and payload in a sentence: the criterion tracked on most grades, and where
    the policy's speed sits against the constant-speed limit."""
    count = Counter(r["tracks"] for r in rs)
    most = ", ".join(f"{k} on {n} of {len(rs)} grades" for k, n in count.most_common())
    with_limit = [r for r in rs if r["limit_bound"] == "=" and math.isfinite(r["limit_kmh"])]
    above = [r["slope_pct"] for r in with_limit if r["policy_minus_limit_kmh"] > 0.0]
    near = [r["slope_pct"] for r in with_limit if -NEAR_LIMIT <= r["policy_minus_limit_kmh"] <= 0]
    text = f"tracks {most}"
    if with_limit:
        text += (
            f"; above the constant-speed limit on {_grades(above)}, within {NEAR_LIMIT:g} km/h "
            f"below it on {_grades(near)} (of {len(with_limit)} grades with an exact limit)"
        )
    return text + "."


def _grades(slopes) -> str:
    return ", ".join(f"{s:g} %" for s in slopes) if slopes else "none"


def write_descent_report(path: Path, policy, rows: list[dict], t, *, wall: float, fig) -> Path:
    """``report.md`` of the long-downgrade learnt limits."""
    stop = t.emergency_stop
    L = ["# Learnt limits on long downgrades", ""]
    L += [
        f"Policy: `{policy.path}` ({policy.algo}, "
        f"{'deterministic' if policy.deterministic else 'stochastic'} actions, observation "
        f"normalisation: {'vecnormalize.pkl' if policy.vecnormalize else 'none'}). Road: "
        f"`LongDownhillEnv` with the `truckgym/LongDownhill-v1` defaults, a descent of "
        f"{t.height_difference:g} m height difference (length H / grade), class "
        f"{t.roughness_class or 'smooth'}, adhesion {t.adhesion}, "
        f"{'with' if stop else 'without'} the emergency stop at the bottom"
        f"{'' if t.anti_lock is None else ', ABS ' + ('on' if t.anti_lock else 'off')}; "
        f"{t.seeds} seed(s) per grade; wall time {wall:.0f} s.",
        "",
        "Over the second half of the descent (front axle; the emergency stop's step excluded): "
        "the settled speed (median; IQR over the seeds), the gear held (median of the runs' "
        "median gears), the endurance brake's mean applied level and power (of its capacity). "
        "Limit: the constant-speed limit of the slope table "
        + (f"(`{'`, `'.join(t.sweep)}`)" if t.sweep else "(no `--sweep` given)")
        + ": the highest grid speed passing every criterion with every slower one passing, and "
        "the criteria failing at the next speed. GSRS: the weight-specific speed for the gross "
        "mass on one grade of the descent's length (65 mph at most). JTG: the fastest design "
        "speed whose maximum grade admits the grade (`-` above 9 %).",
        "",
        f"Margins (worst seed; relative to the limit in brackets): comfort a_v below "
        f"{t.rule.comfort_text} [m/s²], brake hottest drum below 260 C on the drive down "
        "(before the stop's step) [C]"
        + (", stop distance to spare in JTG's stopping sight distance [m]" if stop else "")
        + ". **Tracks**: the criterion with the smallest positive relative margin, with every "
        f"other within {t.tolerance:g} of it; ✗ marks an exceeded one "
        "(`truckgym.eval.learnt_margins`).",
        "",
    ]
    for (vehicle, payload), rs in _lines(rows).items():
        truck = (
            f"Truck: `{vehicle}` at payload {payload:g}, {rs[0]['gross_mass_t']:.1f} t, "
            f"endurance brake of {rs[0]['endurance_capacity_kw']:.0f} kW."
        )
        L += [f"## {vehicle}, payload {payload:g}", "", truck, ""]
        L += [_table(rs, stop), "", f"**{vehicle} @ {payload:g}**: {summary(rs)}", ""]
    L += [f"JTG source: {tables.jtg_source_note()}.", "", f"![learnt limits]({fig.name})", ""]
    path.write_text("\n".join(L) + "\n")
    return path


__all__ = ["NEAR_LIMIT", "plot_descent", "summary", "write_descent_report"]
