"""GSRS, the peer model: the FHWA Grade Severity Rating System's brake-temperature model and its
weight-specific safe descent speeds, computed the way the Wyoming DOT's GSRS program does.

Sources: Johnson, DiMarco & Allen, FHWA-RD-81-185 (1982), the model; the GSRS user manual
FHWA-IP-88-015; the Wyoming DOT's GSRS program (public source, GitHub Vincemikes294/GSRS-Latest,
``frmGSRS.vb``, ``butCompute_Click``), the routine followed here; the transcription in
``shared/reference/reference-data.md`` ("Downhill brake heating"). The constants are data:
``assets/eval/gsrs.toml`` (:class:`GsrsConstants`). US units throughout (F, hp, mph, mi, lb).

Per segment of grade theta (a fraction, positive downhill) and length L [mi] at speed V [mph]:

* K1 = 1.5 (1.1852 + 0.0331 V) [1/h], K2 = 1 / (0.1602 + 0.0078 V) [F/hp]
* F_drag = 459.35 + 0.132 V^2 [lb]; HP_b = (W theta - F_drag) V / 375 - 63.3 [hp]
* T_f = T_0 + (T_inf - T_0 + K2 HP_b) (1 - exp(-K1 L / V)) [F], T_0 the temperature at the top
  of the segment (150 F at the top of the grade), T_inf the ambient (90 F).

Segments are chained (each T_f is the next T_0). At the bottom an emergency stop adds
T_e = 3.11e-7 W V^2 [F]; a speed is safe when T_f + T_e <= the limit (500 F or 530 F). For each
weight class, W_max down in 5,000 lb steps, the program tries every whole speed 1..V_max.

What the program does, followed here (the model functions check their inputs but do not
change them):

* **No clamp on HP_b.** When the engine brake and drag exceed the grade force (light trucks,
  gentle grades, low speeds, upgrades), HP_b < 0 and T_f falls towards T_inf + K2 HP_b, below
  the ambient and even below 0 F (-218 F at 1 mph in the worked case). The program uses HP_b as
  it is (both ``frmGSRS.vb`` and ``frmMain.vb``), so we do too; it makes such speeds "safe".
* **Upgrades** (theta < 0) enter the same formula and cool the brakes the same way.
  ``frmGSRS.vb`` accepts any grade below 1; the later ``frmMain.vb`` rejects negative grades.
* **The speed chosen.** ``frmGSRS.vb`` marks a speed unsafe when T_f + T_e > limit (an equal
  value is safe) and its filter keeps the safe row with the highest T_f + T_e; ``frmMain.vb``
  keeps the highest speed with round(T_f + T_e) < limit. With T_f + T_e rising with speed (the
  cases GSRS is for) both give the highest safe speed, which is what we report (0 when none).
* **The rows listed.** Both filters stop after the first weight class whose speed reaches
  V_max (lighter ones would too): the default here (``min_weight_lb=None``); a number lists
  every class down to it. The program's weight loop runs to W_max - 5000 round(W_max/5000),
  i.e. to 0 lb or below; we stop at the last class above 0 lb.
* **Time** = total length x 60 / speed [min] (the program prints it rounded, CInt).
  The Markdown table rounds like the program's output (round half to even, as VB's CInt).
* V_max has no default in the program (an input); ours is 65 mph (the asset says why).

Worked value (reference-data.md): 80,000 lb, 6 %, 5 mi, 30 mph, T_0 150 F, 90 F ambient:
K1 = 3.2673 1/h, K2 = 2.5368 F/hp, F_drag = 578.15 lb, HP_b = 274.448 hp, so T_f = 417.1 F and
T_e = 22.4 F (the quoted 417 F and 22 F, rounded); T_f + T_e = 439.5 F.

**Difference from the brakes.py variant.** ``truckgym.envs.vehicle.brakes`` has
``gsrs_bottom_temperature`` / ``gsrs_safe_descent_speed``, "the GSRS thermal model with our road
loads", with the older constants of ``assets/vehicle/brakes.toml`` ``[gsrs]``: K1 = 1.1852 +
0.0331 V without the factor 1.5 (slower heating towards the same asymptote), a 73 hp engine
brake instead of 63.3 hp, and HP_b from *our* truck's road loads (its aerodynamic drag and
rolling resistance 0.015 at its mass) instead of F_drag = 459.35 + 0.132 V^2; a single segment,
no emergency-stop term (the 260 C limit is on T_f alone), SI inputs and outputs (m/s, C) and a
continuous speed grid. It isolates GSRS's thermal model for a comparison with our drum model;
this module is GSRS itself, for the peer comparison. With K1 alone reverted (no 1.5) the
worked case gives 343.7 F instead of 417.1 F.

The parts: the model, its constants and checks are :mod:`truckgym.eval.gsrs_model`, the
weight-specific speed table :mod:`truckgym.eval.gsrs_table`; this module is the command and
re-exports both.
"""

from __future__ import annotations

import argparse
import logging
from collections.abc import Sequence

from truckgym.eval import report as rp
from truckgym.eval.gsrs_model import (
    ASSET,
    LENGTH_MAX,
    MAX_SPEED_RANGE,
    TEMPERATURE_RANGE,
    WEIGHT_MAX,
    GsrsConstants,
    check_segments,
    default_constants,
    gsrs_brake_power,
    gsrs_emergency_temperature,
    gsrs_profile_temperature,
    gsrs_segment_temperature,
    parse_segments,
)
from truckgym.eval.gsrs_table import (
    COLUMNS,
    HEADERS,
    GsrsRow,
    GsrsTable,
    weight_specific_speeds,
)

log = logging.getLogger(__name__)


# ----------------------------------------------------------------------------- command
def _profile(grade, length_mi, segments):
    if segments is not None:
        if grade is not None or length_mi is not None:
            raise ValueError("give either segments or grade and length_mi, not both")
        return check_segments(segments)
    if grade is None or length_mi is None:
        raise ValueError(
            "grade and length_mi are both needed without segments, got "
            f"grade={grade!r}, length_mi={length_mi!r}"
        )
    return check_segments([(grade, length_mi)])


#: the command's options but ``--out``: flag, type, help; each defaults to None (GSRS's own value,
#: or not given)
OPTIONS = (
    ("--grade", float, "downgrade of a single segment as a fraction (0.06 = 6 %%)"),
    ("--length-mi", float, "length of that segment [mi]"),
    (
        "--segments",
        str,
        "several segments, top first: 'grade:length_mi,...' "
        "(e.g. '0.06:5,0.04:2'); instead of --grade/--length-mi",
    ),
    ("--max-weight-lb", float, "heaviest weight class [lb] (default 80000)"),
    (
        "--min-weight-lb",
        float,
        "list every class down to this weight [lb] (default: as the "
        "program, down to the first class at the maximum speed)",
    ),
    ("--limit-f", float, "limit on T_f + T_e [F] (default 500; the program offers 500, 530)"),
    ("--t0-f", float, "brake temperature at the top [F] (default 150)"),
    ("--ambient-f", float, "ambient temperature [F] (default 90)"),
    ("--max-speed-mph", int, "highest whole speed tried [mph] (default 65)"),
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    for flag, kind, what in OPTIONS:
        parser.add_argument(flag, type=kind, default=None, help=what)
    parser.add_argument(
        "--out", default="out/gsrs", help="output directory for gsrs_table.csv and gsrs_table.md"
    )


def run(
    grade: float | None = None,
    length_mi: float | None = None,
    segments: str | Sequence | None = None,
    max_weight_lb: float | None = None,
    min_weight_lb: float | None = None,
    limit_f: float | None = None,
    t0_f: float | None = None,
    ambient_f: float | None = None,
    max_speed_mph: int | None = None,
    out: str = "out/gsrs",
) -> GsrsTable:
    """Compute the table, print it (Markdown) and write ``gsrs_table.csv`` and
    ``gsrs_table.md`` to ``out``. Returns the :class:`GsrsTable`."""
    segs = _profile(grade, length_mi, segments)
    table = weight_specific_speeds(
        segs, max_weight_lb, limit_f, min_weight_lb, t0_f, ambient_f, max_speed_mph
    )
    out_path = rp.out_dir(out)
    text = table.to_markdown()
    csv_path = table.to_csv(out_path / "gsrs_table.csv")
    md_path = out_path / "gsrs_table.md"
    md_path.write_text(text)
    print(text, end="")
    log.info("gsrs: %d weight classes; wrote %s and %s", len(table.rows), csv_path, md_path)
    return table


__all__ = [
    "ASSET",
    "COLUMNS",
    "HEADERS",
    "LENGTH_MAX",
    "MAX_SPEED_RANGE",
    "OPTIONS",
    "TEMPERATURE_RANGE",
    "WEIGHT_MAX",
    "GsrsConstants",
    "GsrsRow",
    "GsrsTable",
    "add_arguments",
    "check_segments",
    "default_constants",
    "gsrs_brake_power",
    "gsrs_emergency_temperature",
    "gsrs_profile_temperature",
    "gsrs_segment_temperature",
    "parse_segments",
    "run",
    "weight_specific_speeds",
]


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
