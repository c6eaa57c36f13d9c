"""GSRS, the peer model: hand-computed cells, the worked value, chaining, monotonicity, the
weight-specific speed table, the CLI and bad input (all fast, no PyBullet)."""

from __future__ import annotations

import csv
import dataclasses
import itertools
import math

import pytest

from truckgym import cli
from truckgym.assets import load_toml
from truckgym.eval import gsrs


def test_the_worked_value_of_reference_data():
    # 80,000 lb, 6 %, 5 mi, 30 mph, T_0 150 F, ambient 90 F: quoted T_f = 417 F, T_e = 22 F.
    # By hand: K1 = 1.5 (1.1852 + 0.0331 * 30) = 3.2673 1/h; K2 = 1 / (0.1602 + 0.0078 * 30)
    # = 1 / 0.3942 F/hp; F_drag = 459.35 + 0.132 * 900 = 578.15 lb;
    # HP_b = (80000 * 0.06 - 578.15) * 30 / 375 - 63.3 = 4221.85 * 0.08 - 63.3 = 274.448 hp
    k1, k2, hp_b = 3.2673, 1.0 / 0.3942, 274.448
    t_f = 150.0 + (90.0 - 150.0 + k2 * hp_b) * (1.0 - math.exp(-k1 * 5.0 / 30.0))
    t_e = 3.11e-7 * 80000.0 * 30.0**2  # = 22.392 F
    assert gsrs.gsrs_segment_temperature(0.06, 5.0, 30.0, 80000.0) == pytest.approx(t_f, abs=1e-9)
    assert gsrs.gsrs_emergency_temperature(30.0, 80000.0) == pytest.approx(t_e, abs=1e-12)
    assert gsrs.gsrs_brake_power(0.06, 30.0, 80000.0) == pytest.approx(hp_b, abs=1e-9)
    # The formulas give 417.14 F and 22.39 F; the quoted figures are whole degrees, so a model
    # that computes what the program computes is within the rounding, 0.5 F, of each.
    assert t_f == pytest.approx(417.14, abs=0.01)
    assert abs(t_f - 417.0) < 0.5 and abs(t_e - 22.0) < 0.5


def test_a_second_hand_cell_with_other_inputs():
    # 60,000 lb, 5 %, 3 mi, 40 mph, T_0 200 F, ambient 80 F
    k1 = 1.5 * (1.1852 + 0.0331 * 40)  # = 3.7638 1/h
    k2 = 1.0 / (0.1602 + 0.0078 * 40)  # = 1 / 0.4722 F/hp
    f_drag = 459.35 + 0.132 * 40**2  # = 670.55 lb
    hp_b = (60000 * 0.05 - f_drag) * 40 / 375 - 63.3  # = 185.175 hp
    t_f = 200.0 + (80.0 - 200.0 + k2 * hp_b) * (1.0 - math.exp(-k1 * 3.0 / 40.0))
    assert (k1, f_drag, hp_b) == pytest.approx((3.7638, 670.55, 185.175), abs=1e-3)
    got = gsrs.gsrs_segment_temperature(0.05, 3.0, 40.0, 60000.0, t0_f=200.0, ambient_f=80.0)
    assert got == pytest.approx(t_f, abs=1e-9)


def test_negative_brake_power_is_not_clamped_as_in_the_program():
    # 20,000 lb on 2 % at 10 mph: the 63.3 hp engine brake exceeds the grade force, HP_b < 0,
    # and (like frmGSRS.vb) the model cools the brakes towards T_inf + K2 HP_b, below ambient.
    hp_b = (20000 * 0.02 - (459.35 + 0.132 * 100)) * 10 / 375 - 63.3  # = -65.2347 hp
    k1, k2 = 1.5 * (1.1852 + 0.331), 1.0 / (0.1602 + 0.078)
    t_f = 150.0 + (90.0 - 150.0 + k2 * hp_b) * (1.0 - math.exp(-k1 * 1.0 / 10.0))
    assert gsrs.gsrs_brake_power(0.02, 10.0, 20000.0) == pytest.approx(hp_b, abs=1e-9)
    got = gsrs.gsrs_segment_temperature(0.02, 1.0, 10.0, 20000.0)
    assert got == pytest.approx(t_f, abs=1e-9) and got < 90.0
    # an upgrade cools the same way
    assert gsrs.gsrs_segment_temperature(-0.03, 1.0, 30.0, 80000.0) < 90.0


def test_two_halves_chain_to_the_whole_segment():
    # T relaxes exponentially to the same asymptote, so exp(-a) exp(-a) = exp(-2a): L/2 + L/2 = L
    for grade, length, v, w in (
        (0.06, 5.0, 30.0, 80000.0),
        (0.04, 8.0, 45.0, 60000.0),
        (0.01, 3.0, 20.0, 30000.0),
    ):
        whole = gsrs.gsrs_segment_temperature(grade, length, v, w)
        half = gsrs.gsrs_segment_temperature(grade, length / 2, v, w)
        # an end temperature below ambient is passed on unchecked by the profile function
        two = gsrs.gsrs_profile_temperature([(grade, length / 2)] * 2, v, w)
        assert two == pytest.approx(whole, abs=1e-9)
        if half >= -100.0:
            again = gsrs.gsrs_segment_temperature(grade, length / 2, v, w, t0_f=half)
            assert again == pytest.approx(whole, abs=1e-9)
    assert gsrs.gsrs_segment_temperature(0.06, 0.0, 30.0, 80000.0, t0_f=123.0) == 123.0


def test_segment_order_matters_and_is_chained_top_first():
    steep, gentle = (0.07, 3.0), (0.02, 3.0)
    v, w = 35.0, 80000.0
    mid = gsrs.gsrs_segment_temperature(*steep, v, w)
    by_hand = gsrs.gsrs_segment_temperature(*gentle, v, w, t0_f=mid)
    steep_first = gsrs.gsrs_profile_temperature([steep, gentle], v, w)
    steep_last = gsrs.gsrs_profile_temperature([gentle, steep], v, w)
    assert steep_first == pytest.approx(by_hand, abs=1e-9)
    assert steep_last > steep_first + 50.0  # the steep part last ends hotter


def test_temperature_rises_with_weight_length_and_grade():
    temps = [gsrs.gsrs_segment_temperature(0.06, 5.0, 30.0, w) for w in range(40000, 90001, 5000)]
    assert all(b > a for a, b in itertools.pairwise(temps))
    temps = [gsrs.gsrs_segment_temperature(0.06, x, 30.0, 80000.0) for x in (1, 2, 4, 8, 16)]
    assert all(b > a for a, b in itertools.pairwise(temps))
    temps = [gsrs.gsrs_segment_temperature(g, 5.0, 30.0, 80000.0) for g in (0.03, 0.05, 0.07)]
    assert all(b > a for a, b in itertools.pairwise(temps))
    t_e = [gsrs.gsrs_emergency_temperature(v, 80000.0) for v in (10, 20, 40)]
    assert t_e == pytest.approx([2.488, 9.952, 39.808])  # 3.11e-7 * 80000 * V^2


def test_max_speed_falls_with_weight_and_grade():
    table = gsrs.weight_specific_speeds([(0.08, 6.0)], 80000.0, min_weight_lb=5000.0)
    speeds = [r.max_speed_mph for r in table.rows]
    assert all(b >= a for a, b in itertools.pairwise(speeds))  # lighter: faster
    assert speeds[0] < speeds[-1] == 65
    by_grade = [
        gsrs.weight_specific_speeds([(g, 5.0)], 80000.0).rows[0].max_speed_mph
        for g in (0.05, 0.06, 0.07, 0.08, 0.09)
    ]
    assert all(b <= a for a, b in itertools.pairwise(by_grade))
    assert by_grade[0] > by_grade[-1]


def test_the_6_percent_5_mile_table():
    table = gsrs.weight_specific_speeds([(0.06, 5.0)], 80000.0)
    top = table.rows[0]
    assert (top.weight_lb, top.max_speed_mph) == (80000.0, 55)
    # 55 mph is safe and 56 mph is not (T_f + T_e against 500 F)
    for v, safe in ((55, True), (56, False)):
        t = gsrs.gsrs_segment_temperature(0.06, 5.0, v, 80000.0)
        assert (t + gsrs.gsrs_emergency_temperature(v, 80000.0) <= 500.0) is safe
    assert top.t_descent_f == pytest.approx(gsrs.gsrs_segment_temperature(0.06, 5.0, 55, 80000))
    assert top.t_emergency_f == pytest.approx(3.11e-7 * 80000 * 55**2)
    assert top.t_final_f == pytest.approx(top.t_descent_f + top.t_emergency_f)
    assert top.time_min == pytest.approx(5.0 * 60.0 / 55.0)
    assert (round(top.t_descent_f), round(top.t_emergency_f), round(top.t_final_f)) == (
        424,
        75,
        499,
    )
    # the program's filter stops at the first class that reaches the maximum speed
    assert [(r.weight_lb, r.max_speed_mph) for r in table.rows] == [(80000.0, 55), (75000.0, 65)]
    assert table.rows[1].max_speed_mph == table.max_speed_mph == 65


def test_table_structure_weights_down_in_5000_lb_steps():
    table = gsrs.weight_specific_speeds([(0.06, 5.0)], 80000.0, min_weight_lb=5000.0)
    weights = [r.weight_lb for r in table.rows]
    assert weights[0] == 80000.0 and weights[-1] == 5000.0 and len(weights) == 16
    assert {a - b for a, b in itertools.pairwise(weights)} == {5000.0}
    odd = gsrs.weight_specific_speeds([(0.06, 5.0)], 72500.0, min_weight_lb=1.0)
    assert [r.weight_lb for r in odd.rows][-2:] == [7500.0, 2500.0]  # stops above 0 lb
    some = gsrs.weight_specific_speeds([(0.06, 5.0)], 80000.0, min_weight_lb=62000.0)
    assert [r.weight_lb for r in some.rows] == [80000.0, 75000.0, 70000.0, 65000.0]
    assert (table.limit_f, table.t0_f, table.ambient_f) == (500.0, 150.0, 90.0)
    assert table.speed(75000.0) == 65
    hotter = gsrs.weight_specific_speeds([(0.06, 5.0)], 80000.0, limit_f=530.0)
    assert hotter.rows[0].max_speed_mph > table.rows[0].max_speed_mph
    with pytest.raises(dataclasses.FrozenInstanceError):
        table.limit_f = 1.0  # type: ignore[misc]


def test_a_class_without_a_safe_speed():
    # drums already at 700 F at the top: no speed keeps T_f + T_e <= 500 F
    table = gsrs.weight_specific_speeds([(0.06, 0.01)], 10000.0, t0_f=700.0)
    assert [r.weight_lb for r in table.rows] == [10000.0, 5000.0]
    assert all(
        r.max_speed_mph == 0 and r.t_final_f is None and r.time_min is None for r in table.rows
    )
    assert "| 10000 | 0 | - | - | - | - |" in table.to_markdown()


def test_markdown_and_csv(tmp_path):
    table = gsrs.weight_specific_speeds([(0.06, 5.0), (0.04, 2.0)], 80000.0)
    md = table.to_markdown()
    assert "6 % x 5 mi, 4 % x 2 mi" in md and "limit 500 F" in md
    assert "| weight [lb] | max speed [mph] | T_desc [F] | T_emerg [F] | T_final [F] |" in md
    path = table.to_csv(tmp_path / "t.csv")
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == list(gsrs.COLUMNS)
    assert len(rows) == len(table.rows)
    assert float(rows[0]["t_final_f"]) == pytest.approx(table.rows[0].t_final_f, rel=1e-5)
    assert table.total_length_mi == 7.0


def test_constants_come_from_the_asset_with_units_and_sources():
    doc = load_toml("eval/gsrs.toml")["params"]
    c = gsrs.GsrsConstants.from_asset()
    assert set(doc) == {f.name for f in dataclasses.fields(c)}
    for entry in doc.values():
        assert entry["unit"] and entry["source"]
    assert (c.k1_factor, c.k1_intercept, c.k1_slope) == (1.5, 1.1852, 0.0331)
    assert (c.k2_intercept, c.k2_slope, c.engine_brake_power) == (0.1602, 0.0078, 63.3)
    assert (c.drag_constant, c.drag_quadratic, c.emergency_coefficient) == (459.35, 0.132, 3.11e-7)
    assert (c.initial_temperature, c.ambient_temperature, c.temperature_limit) == (150, 90, 500)
    assert c.weight_step == 5000.0


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"k1_intercept": 0.0}, "k1_intercept must be > 0"),
        ({"engine_brake_power": -1.0}, "engine_brake_power must be >= 0"),
        ({"max_speed": 64.5}, r"max_speed must be a whole number in \[1, 150\]"),
        ({"temperature_limit": 80.0}, "temperature_limit must be > ambient_temperature"),
        ({"drag_quadratic": float("nan")}, "drag_quadratic must be finite"),
    ],
)
def test_constants_validation_names_the_field(change, message):
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(gsrs.default_constants(), **change)


def _seg(**kw):
    args = {"grade": 0.06, "length_mi": 5.0, "speed_mph": 30.0, "weight_lb": 80000.0} | kw
    return gsrs.gsrs_segment_temperature(**args)


def _table(**kw):
    return gsrs.weight_specific_speeds(**({"segments": [(0.06, 5.0)]} | kw))


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: _seg(grade=float("nan")), r"grade must be in \(-1, 1\)"),
        (lambda: _seg(grade=1.0), r"grade must be in \(-1, 1\)"),
        (lambda: _seg(length_mi=-1.0), r"length_mi must be in \[0, 1000\]"),
        (lambda: _seg(weight_lb=0.0), r"weight_lb must be in \(0, 1e\+06\]"),
        (lambda: _seg(speed_mph=0.5), r"speed_mph must be in \[1, 150\]"),
        (lambda: _seg(speed_mph="fast"), "speed_mph must be a number"),
        (lambda: _seg(t0_f=float("inf")), r"t0_f must be in \[-100, 2000\]"),
        (lambda: _seg(ambient_f=float("nan")), "ambient_f must be in"),
        (lambda: gsrs.gsrs_emergency_temperature(30.0, -5.0), "weight_lb must be in"),
        (lambda: gsrs.gsrs_profile_temperature([], 30.0, 8e4), "at least one"),
        (
            lambda: gsrs.gsrs_profile_temperature([(0.06,)], 30.0, 8e4),
            r"segments\[0\] must be a \(grade, length_mi\) pair",
        ),
        (
            lambda: gsrs.gsrs_profile_temperature([(0.06, 5), (0.05, -1)], 30.0, 8e4),
            r"segments\[1\] length_mi must be in \[0, 1000\]",
        ),
        (lambda: gsrs.gsrs_profile_temperature(5.0, 30.0, 8e4), "sequence of"),
        (lambda: _table(segments="0.06-5"), "grade:length_mi"),
        (lambda: _table(limit_f=float("inf")), r"limit_f must be in \(90, 2000\]"),
        (lambda: _table(limit_f=80.0), "limit_f must be in"),
        (lambda: _table(max_speed_mph=30.5), "max_speed_mph must be a whole number"),
        (lambda: _table(max_speed_mph=0), r"max_speed_mph must be a whole number in \[1, 150\]"),
        (lambda: _table(max_weight_lb=-1.0), "max_weight_lb must be in"),
        (lambda: _table(min_weight_lb=90000.0), r"min_weight_lb must be in \(0, 80000\]"),
        (lambda: gsrs.run(grade=0.06), "grade and length_mi are both needed"),
        (lambda: gsrs.run(grade=0.06, length_mi=5, segments="0.06:5"), "either segments"),
    ],
)
def test_bad_input_names_the_argument(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_run_writes_the_files_and_prints_the_table(tmp_path, capsys):
    out = tmp_path / "gsrs"
    table = gsrs.run(grade=0.06, length_mi=5.0, max_weight_lb=80000.0, out=str(out))
    assert isinstance(table, gsrs.GsrsTable)
    printed = capsys.readouterr().out
    assert "| 80000 | 55 | 424 | 75 | 499 | 5 |" in printed
    assert (out / "gsrs_table.md").read_text() == table.to_markdown()
    assert (out / "gsrs_table.csv").read_text().startswith(",".join(gsrs.COLUMNS))
    with pytest.raises(ValueError, match="out must be a directory"):
        gsrs.run(grade=0.06, length_mi=5.0, out=str(out / "gsrs_table.csv"))


def test_the_cli_subcommand(tmp_path, capsys):
    assert cli.COMMANDS["gsrs"][0] == "truckgym.eval.gsrs"
    args = cli.build_parser().parse_args(
        [
            "gsrs",
            "--segments",
            "0.06:5,0.04:2",
            "--limit-f",
            "530",
            "--t0-f",
            "160",
            "--ambient-f",
            "90",
            "--max-weight-lb",
            "70000",
            "--out",
            str(tmp_path),
        ]
    )
    assert (args.segments, args.limit_f, args.t0_f, args.max_weight_lb) == (
        "0.06:5,0.04:2",
        530.0,
        160.0,
        70000.0,
    )
    assert (
        cli.main(
            [
                "gsrs",
                "--grade",
                "0.06",
                "--length-mi",
                "5",
                "--min-weight-lb",
                "60000",
                "--out",
                str(tmp_path),
                "-q",
            ]
        )
        == 0
    )
    printed = capsys.readouterr().out
    assert printed.count("\n| ") == 6  # header + 5 classes, 80000 .. 60000 lb
    assert (tmp_path / "gsrs_table.csv").is_file() and (tmp_path / "gsrs_table.md").is_file()
