"""The references the learnt limits of the long-downgrade world are set beside, per vehicle,
payload and grade: the evaluator's constant-speed limit (from ``truckgym slope-table`` CSVs),
GSRS's weight-specific speed (the faithful GSRS model) and JTG D20's design speed for the
grade.

* **Constant-speed limit** (:func:`speed_limit`): on the sweep's cells of that vehicle, payload
  and slope, the highest grid speed whose cell passes every criterion it was judged by (the
  slope table's *combined* verdict: its ``<criterion>_ok`` columns), every slower grid speed
  passing too (:func:`~truckgym.eval.tables.max_slope` on the speed grid: ``=`` exact, ``>=``
  the grid's fastest passed, ``<`` not even its slowest). The *binding* criteria are those that
  failed at the first refused speed (none for ``>=``). The sweep must be a long downgrade of
  the same descent (``descent_length_m`` = height difference / slope). Sweeps of both gear
  choices (``truckgym slope-table --gear auto|low``; a CSV without a ``gear`` column is
  ``auto``) give a limit each (``limit_auto_kmh``, ``limit_low_kmh`` and their bounds), and
  the limit is the faster of the two on the grid (``limit_gear`` names it): a constant-speed
  driver may pick the gear too, and a policy that holds a lower gear than the shift
  schedule's gets its engine braking.
* **GSRS** (:func:`gsrs_speed`): the highest whole mph whose T_f + T_e stays within 500 F for
  the vehicle's gross mass on one constant grade of the descent's length, the benchmark's
  ``gsrs`` baseline (:meth:`~truckgym.agents.baselines.GSRSRule.gsrs_speed`, on
  :func:`~truckgym.eval.gsrs_table.weight_specific_speeds`); GSRS's table stops at 65 mph.
* **JTG D20** (:func:`jtg_design_speed`): the fastest design speed whose maximum grade admits
  the grade (``assets/roads/jtg_d20.toml``); NaN above the slowest class's 9 %.
"""

from __future__ import annotations

import math
from pathlib import Path

from truckgym.eval import report as rp
from truckgym.eval import tables
from truckgym.eval.criteria import CRITERIA
from truckgym.eval.sweep import GEARS

#: [m] how far a sweep's descent may differ from the runs' and still be the same descent
DESCENT_TOLERANCE = 0.5
#: the slope-table columns a sweep needs here
SWEEP_NEEDS = ("slope_pct", "speed_kmh", "outcome", "vehicle", "payload", "descent_length_m")


def jtg_design_speed(slope_pct: float) -> float:
    """[km/h] JTG D20's fastest design speed whose maximum grade is at least ``slope_pct``
    [%]; NaN when the grade is steeper than every class allows."""
    ok = [j.design_speed for j in tables.jtg_limits()[0] if j.max_grade_pct >= slope_pct - 1e-9]
    return max(ok) if ok else math.nan


def gsrs_speed(slope_pct: float, length_m: float, mass_kg: float) -> float:
    """[km/h] GSRS's weight-specific speed for ``length_m`` [m] of ``slope_pct`` [%] at the
    gross mass ``mass_kg`` [kg]; 0 when no whole mph is safe."""
    from truckgym.agents.baselines import GSRSRule

    return GSRSRule.gsrs_speed(slope_pct / 100.0, length_m, mass_kg)


def read_sweeps(paths) -> list[dict]:
    """The cells of the slope-table CSVs ``paths`` (one per vehicle and payload, or several in
    one); ``ValueError`` naming ``sweep`` for a missing file or a CSV without the columns."""
    rows = []
    for path in paths:
        p = Path(path)
        if not p.is_file():
            raise ValueError(f"sweep must be a slope_table.csv, got {str(path)!r}: no such file")
        got = rp.read_csv(p)
        missing = set(SWEEP_NEEDS) - set(got[0] if got else {})
        if missing:
            raise ValueError(
                f"sweep {str(path)!r} is not a slope_table.csv of this version "
                f"(missing {sorted(missing)})"
            )
        for r in got:
            if cell_gear(r) not in GEARS:
                raise ValueError(
                    f"sweep {str(path)!r}: gear must be one of {GEARS}, got {r['gear']!r}"
                )
        rows += [{**r, "_path": str(path)} for r in got]
    return rows


def _ok(text) -> bool | None:
    """A ``<criterion>_ok`` cell read back from the CSV (empty: not judged)."""
    return None if text in ("", None) else str(text) == "True"


def cell_gear(row: dict) -> str:
    """The gear choice of a sweep's cell (``auto`` for a CSV of before the ``gear`` column)."""
    return row.get("gear") or "auto"


def sweep_cells(
    rows: list[dict], vehicle: str, payload: float, slope_pct: float, gear: str | None = None
) -> list[dict]:
    """The sweep's cells of ``vehicle`` (its name) at ``payload`` [-] and ``slope_pct`` [%]
    (of the gear choice ``gear`` only, unless None), slowest first."""
    cells = [
        r
        for r in rows
        if r["vehicle"] == vehicle
        and math.isclose(float(r["payload"]), payload, abs_tol=1e-9)
        and math.isclose(float(r["slope_pct"]), slope_pct, abs_tol=1e-9)
        and (gear is None or cell_gear(r) == gear)
    ]
    return sorted(cells, key=lambda r: float(r["speed_kmh"]))


def check_descent(cells: list[dict], length_m: float) -> None:
    """``ValueError`` naming ``sweep`` when its cells are of another descent than ``length_m``
    [m] (a slope table at another height difference or the paper road's 2000 m)."""
    for r in cells:
        got = float(r["descent_length_m"])
        if not abs(got - length_m) <= DESCENT_TOLERANCE:
            raise ValueError(
                f"sweep {r['_path']!r} has a {got:g} m descent at {float(r['slope_pct']):g} % "
                f"for {r['vehicle']}, these runs {length_m:g} m: give the slope table of the "
                "same height difference (truckgym slope-table --height-difference H)"
            )


def speed_limit(cells: list[dict]) -> dict:
    """The constant-speed limit of one vehicle, payload and slope from its cells (module
    notes): ``limit_kmh``, ``limit_bound`` (``=``, ``>=``, ``<``), ``limit_binding`` (the
    criteria failing at the first refused speed, ``;``-joined) and the margins of the cell at
    the limit (``limit_<criterion>_margin``); NaN / empty without cells."""
    out = {"limit_kmh": math.nan, "limit_bound": "", "limit_binding": ""}
    out |= {f"limit_{c}_margin": math.nan for c in CRITERIA}
    if not cells:
        return out
    judged = [c for c in CRITERIA if _ok(cells[0].get(f"{c}_ok")) is not None]
    passed = [
        r["outcome"] == "completed" and all(_ok(r.get(f"{c}_ok")) for c in judged) for r in cells
    ]
    speeds = [float(r["speed_kmh"]) for r in cells]
    m = tables.max_slope(speeds, passed)
    out["limit_kmh"], out["limit_bound"] = m.value, m.bound
    refused = None if m.bound == ">=" else passed.index(False)
    if refused is not None:
        r = cells[refused]
        failed = [c for c in judged if not _ok(r.get(f"{c}_ok"))]
        out["limit_binding"] = ";".join(failed) or str(r.get("reason", ""))
    if m.bound != "<":
        at = cells[speeds.index(m.value)]
        for c in judged:
            v = at.get(f"{c}_margin", "")
            out[f"limit_{c}_margin"] = float(v) if v not in ("", None) else math.nan
    return out


def references(
    sweep_rows: list[dict] | None,
    vehicle: str,
    payload: float,
    slope_pct: float,
    *,
    length_m,
    mass_kg,
) -> dict:
    """The references of one vehicle (name), payload, slope [%], descent ``length_m`` [m] and
    gross mass ``mass_kg`` [kg]: the sweep's limit (:func:`speed_limit`, the faster of the gear
    choices swept, ``limit_gear``; per gear ``limit_<gear>_kmh`` and ``limit_<gear>_bound``;
    NaN without a sweep),
    ``gsrs_kmh`` and ``jtg_kmh``."""
    limits = {}
    for gear in GEARS:
        cells = (
            [] if sweep_rows is None else sweep_cells(sweep_rows, vehicle, payload, slope_pct, gear)
        )
        check_descent(cells, length_m)
        if cells:
            limits[gear] = speed_limit(cells)
    best = max(limits, key=lambda g: _rank(limits[g]), default=None)
    return {
        **(speed_limit([]) if best is None else limits[best]),
        "limit_gear": best or "",
        **{
            f"limit_{g}_{k}": limits[g][f"limit_{k}"] if g in limits else empty
            for g in GEARS
            for k, empty in (("kmh", math.nan), ("bound", ""))
        },
        "gsrs_kmh": gsrs_speed(slope_pct, length_m, mass_kg),
        "jtg_kmh": jtg_design_speed(slope_pct),
    }


def _rank(limit: dict) -> tuple[bool, float, int]:
    """Order of two limits: a limit on the grid over none (``<``: even the slowest speed
    refused, whatever the grid's slowest is), then the faster, and at the same speed ``>=`` (may
    be faster) over ``=``; the first gear of :data:`GEARS` (``auto``) wins a tie."""
    bound = limit["limit_bound"]
    return (bound != "<", limit["limit_kmh"], {"<": 0, "=": 1, ">=": 2}[bound])


__all__ = [
    "DESCENT_TOLERANCE",
    "SWEEP_NEEDS",
    "cell_gear",
    "check_descent",
    "gsrs_speed",
    "jtg_design_speed",
    "read_sweeps",
    "references",
    "speed_limit",
    "sweep_cells",
]
