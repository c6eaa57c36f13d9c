"""The outputs: the per-station and per-segment tables, the figure and ``report.md``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from truckgym.eval import report as rp
from truckgym.eval.speed_profile.drives import on_grid
from truckgym.eval.speed_profile.params import CRITERIA, SEGMENT_COLUMNS, STATION_COLUMNS
from truckgym.eval.speed_profile.signs import allowed_speed, per_station


def _plot_column(ax, s_km, columns: dict, key: str, **style) -> None:
    """``columns[key]`` against the station [km] on ``ax``, unless the column is ``None``."""
    if columns.get(key) is not None:
        ax.plot(s_km, columns[key], **style)


def plot(path: Path, prof: dict, segments, columns: dict, title: str) -> Path:
    """Elevation and curvature above; advised speed, signs and drum temperature below."""
    plt = rp.pyplot()
    s_km = prof["station"] / 1000.0
    fig, (ax1, ax2) = plt.subplots(
        2, 1, figsize=(11, 7), sharex=True, gridspec_kw={"height_ratios": [1, 1.4]}
    )
    ax1.plot(s_km, prof["z"], color="k", lw=1.5, label="elevation")
    ax1.set_ylabel("elevation [m]")
    ax1b = ax1.twinx()
    ax1b.plot(s_km, 1000.0 * prof["curvature"], color="tab:purple", lw=1.0, label="curvature")
    ax1b.set_ylabel("curvature [1/km]", color="tab:purple")
    ax1.set_title(title, fontsize=10)
    ax1.grid(alpha=0.3)
    ax2.plot(s_km, columns["limit_kmh"], color="0.6", lw=0.8, label="lowest limit (unrounded)")
    ax2.plot(
        s_km,
        columns["drive_speed_kmh"],
        color="tab:blue",
        lw=1.0,
        alpha=0.8,
        label=f"drive ({columns['drive_name']})",
    )
    _plot_column(
        ax2,
        s_km,
        columns,
        "verify_speed_kmh",
        color="tab:green",
        lw=1.0,
        label="verification drive (signs obeyed)",
    )
    xs = [g.start / 1000.0 for g in segments] + [segments[-1].end / 1000.0]
    ys = [g.sign for g in segments] + [segments[-1].sign]
    ax2.step(xs, ys, where="post", color="tab:red", lw=2.0, label="signed limit")
    for g in segments:
        ax2.annotate(
            f"{g.sign:.0f}",
            (g.start / 1000.0, g.sign),
            xytext=(0, 10),
            textcoords="offset points",
            ha="center",
            fontsize=8,
            fontweight="bold",
            bbox={"boxstyle": "circle", "fc": "white", "ec": "red", "lw": 1.5},
        )
        ax2.text(
            0.5 * (g.start + g.end) / 1000.0,
            3.0,
            g.binding,
            ha="center",
            fontsize=7,
            rotation=90,
            va="bottom",
            color="0.3",
        )
    ax2.set_ylabel("speed [km/h]")
    ax2.set_xlabel("station [km]")
    ax2.set_ylim(0, max(ys) + 25)
    ax2.grid(alpha=0.3)
    ax2b = ax2.twinx()
    ax2b.plot(
        s_km,
        columns["drive_brake_temperature_c"],
        color="tab:orange",
        lw=1.0,
        ls="--",
        label="drum T, drive",
    )
    _plot_column(
        ax2b,
        s_km,
        columns,
        "verify_brake_temperature_c",
        color="tab:orange",
        lw=1.5,
        label="drum T, verification",
    )
    ax2b.axhline(columns["brake_limit"], color="tab:orange", lw=0.8, ls=":")
    ax2b.set_ylabel("hottest drum [C]", color="tab:orange")
    ax2b.set_ylim(
        0,
        max(
            columns["brake_limit"] * 1.3, 1.1 * float(np.max(columns["drive_brake_temperature_c"]))
        ),
    )
    h1, l1 = ax2.get_legend_handles_labels()
    h2, l2 = ax2b.get_legend_handles_labels()
    ax2.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper right", ncol=2)
    fig.tight_layout()
    return rp.save(fig, path)


def segment_rows(model, prof, segments, adv, check_segs, vres, stops, lowered, history):
    """One row per signed segment (``SEGMENT_COLUMNS``)."""
    s = prof["station"]
    found = history[-1]["violations"] if history else []
    rows = []
    for i, g in enumerate(segments):
        keep = (
            (s >= g.start - 1e-9) & (s < g.end - 1e-9)
            if i < len(segments) - 1
            else (s >= g.start - 1e-9)
        )
        if not keep.any():
            keep = np.abs(s - g.start) == np.min(np.abs(s - g.start))
        k = np.abs(prof["curvature"][keep])
        row = {
            "segment": i + 1,
            "start_m": g.start,
            "end_m": g.end,
            "length_m": g.length,
            "sign_kmh": g.sign,
            "binding": g.binding,
            "advised_min_kmh": float(np.min(adv["advised"][keep])),
            "cross_check_kmh": (
                min(x.sign for x in check_segs if x.end > g.start and x.start < g.end)
                if check_segs
                else 0.0
            ),
            "lowered_steps": lowered.get(i, 0),
            "mean_grade": float(
                (prof["z"][keep][-1] - prof["z"][keep][0]) / max(s[keep][-1] - s[keep][0], 1e-9)
            ),
            "min_radius_m": float(1.0 / k.max()) if k.max() > 1e-6 else 0.0,
        }
        if vres is not None and vres["station"].size:
            st = vres["station"]
            m = (st >= g.start) & (st < g.end)
            if m.any():
                over = 3.6 * vres["speed"][m] - allowed_speed(
                    segments, st[m], model.params.sign_deceleration
                )
                row.update(
                    {
                        "verify_max_speed_kmh": float(3.6 * vres["speed"][m].max()),
                        "verify_max_overspeed_kmh": float(max(over.max(), 0.0)),
                        "verify_max_brake_temperature_c": float(vres["brake_temperature"][m].max()),
                        "verify_max_ltr": float(np.abs(vres["ltr"][m]).max()),
                    }
                )
        for r in stops:
            if g.start <= r["stop_at"] < g.end:
                row["stop_station_m"] = r["stop_at"]
                row["stop_margin_m"] = float(r["stop"]["margin"]) if r["stop"] else -1e9
        v = [f[2] for f in found if g.start <= f[1] < g.end or (f[0] == "invalid")]
        row["violations"] = "; ".join(v)
        row["ok"] = not v if vres is not None else None
        for key in SEGMENT_COLUMNS:
            row.setdefault(key, 0.0 if key not in ("ok", "violations") else "")
        rows.append(row)
    return rows


def write_report(path: Path, road, cfg, payload, res: dict) -> Path:
    """``report.md``: the choice of drive, the signs, the verification, the times."""
    p = res["params"]
    lines = [
        f"# Truck speed-limit profile: {Path(road).name}",
        "",
        f"Vehicle {cfg.name}, payload {payload:g} ({cfg.gross_mass / 1000:.1f} t); "
        f"cap {res['cap']:g} km/h; sign step {p.sign_step:g} km/h; segments >= "
        f"{p.min_segment_length:g} m.",
        "",
        f"Drive: {res['choice']}.",
        "",
        f"LTR per m/s^2: {res['ltr_gain']:.3f} ({res['ltr_gain_text']}).",
        "",
        rp.md_table(
            (
                "segment",
                "from [m]",
                "to [m]",
                "sign [km/h]",
                "binding",
                "cross-check [km/h]",
                "verify max T [C]",
                "verify max |LTR|",
                "stop margin [m]",
                "ok",
            ),
            [
                (
                    r["segment"],
                    f"{r['start_m']:.0f}",
                    f"{r['end_m']:.0f}",
                    f"{r['sign_kmh']:.0f}",
                    r["binding"],
                    f"{r['cross_check_kmh']:.0f}",
                    f"{r['verify_max_brake_temperature_c']:.0f}",
                    f"{r['verify_max_ltr']:.2f}",
                    f"{r['stop_margin_m']:.1f}" if r["stop_station_m"] else "-",
                    {True: "yes", False: "NO", None: "-"}[r["ok"]] if r["ok"] != "" else "-",
                )
                for r in res["segment_rows"]
            ],
        ),
        "",
    ]
    for h in res["history"]:
        lines.append(
            f"- verification {h['iteration']}: signs {h['signs']}; "
            + ("; ".join(v[2] for v in h["violations"]) or "no criterion violated")
            + ("; " + "; ".join(h.get("notes", [])) if h.get("notes") else "")
        )
    lines += [
        "",
        f"Verified: {res['verified']}.",
        "",
        f"GeoJSON: {res['geojson'] or 'not written: ' + res['geojson_reason']}.",
        "",
        f"Run time: {res['wall_time_s']:.0f} s wall, {res['cpu_time_s']:.0f} s CPU "
        "(this process and the drives' workers).",
        "",
    ]
    path.write_text("\n".join(lines))
    return path


def station_table(
    prof: dict,
    settled,
    segments,
    *,
    drive: dict,
    cross_check: dict | None,
    verification: dict | None,
    cap: float,
) -> tuple[dict, list[dict]]:
    """The per-station columns (``STATION_COLUMNS``, arrays) and the CSV rows made of them, a
    non-finite limit written as the ``cap`` [km/h], any other as 0. ``settled``: the limits,
    advice and drive temperature of :func:`~truckgym.eval.speed_profile.limits.settle_signs`;
    ``drive``, ``cross_check`` and ``verification`` are drives' results (their traces go on
    the grid)."""
    s = prof["station"]
    check, vres = cross_check, verification
    limits, advice = settled.limits, settled.advice
    sign_v, sign_b = per_station(segments, s)
    cols = {
        "station_m": s,
        "x_m": prof["x"],
        "y_m": prof["y"],
        "elevation_m": prof["z"],
        "grade": prof["grade"],
        "curvature_1pm": prof["curvature"],
        "cross_slope": prof["cross_slope"],
        "drive_speed_kmh": 3.6 * on_grid(drive, "speed", s),
        "drive_brake_temperature_c": settled.drive_temperature,
        "drive_ltr": on_grid(drive, "ltr", s),
        **{f"limit_{c}_kmh": np.minimum(limits[c], cap) for c in CRITERIA},
        "cap_kmh": np.full(len(s), cap),
        "limit_kmh": advice["limit"],
        "binding": advice["binding"],
        "advised_kmh": advice["advised"],
        "sign_kmh": sign_v,
        "sign_binding": sign_b,
        "cross_check_speed_kmh": 3.6 * on_grid(check, "speed", s) if check else np.zeros(len(s)),
        "cross_check_brake_temperature_c": (
            on_grid(check, "brake_temperature", s) if check else np.zeros(len(s))
        ),
        "verify_speed_kmh": 3.6 * on_grid(vres, "speed", s) if vres else np.zeros(len(s)),
        "verify_brake_temperature_c": (
            on_grid(vres, "brake_temperature", s) if vres else np.zeros(len(s))
        ),
    }
    rows = [
        {k: (cols[k][i] if np.ndim(cols[k]) else cols[k]) for k in STATION_COLUMNS}
        for i in range(len(s))
    ]
    for r in rows:
        for k, v in r.items():
            if isinstance(v, float | np.floating) and not math.isfinite(v):
                r[k] = cap if k.startswith("limit_") else 0.0
    return cols, rows
