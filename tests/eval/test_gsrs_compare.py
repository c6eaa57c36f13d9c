"""Our brake thermal model against GSRS (``truckgym gsrs-compare``): the mechanism
decomposition against hand computation, the vehicle set-up, a tiny cell end to end, bad input
and the CLI (fast); slow: two grades and two lengths, the lumped model with our terms against
the simulation."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from truckgym import cli
from truckgym.envs.vehicle.brakes import convection_coefficient
from truckgym.envs.vehicle.config import VehicleConfig
from truckgym.eval import gsrs
from truckgym.eval import gsrs_compare as gc

HP = 745.69987158227022  # [W/hp]
WORKED = {
    "grade": 0.06,
    "length_m": 5 * 1609.344,
    "speed_kmh": 30 * 1.609344,
    "weight_lb": 80000.0,
    "t0_f": 150.0,
    "ambient_f": 90.0,
}


def _gsrs_own_balance() -> gc.OurBalance:
    """GSRS's own terms of the worked cell, in SI, as if they were ours."""
    # by hand: 80000 lb x 0.06 x 30 mph / 375 = 384 hp; F_drag = 459.35 + 0.132 x 900 =
    # 578.15 lb, x 30 / 375 = 46.252 hp; engine brake 63.3 hp; HP_b = 274.448 hp;
    # G = 1/K2 = 0.1602 + 0.0078 x 30 = 0.3942 hp/F; C = 1/(K1 K2) = 0.3942 / 3.2673 hp h/F
    g_w_k = 0.3942 * HP * 1.8
    c_j_k = 0.3942 / 3.2673 * HP * 3600.0 * 1.8
    return gc.OurBalance(
        p_grade=384.0 * HP,
        p_aero=0.0,
        p_rolling=46.252 * HP,
        p_tire_slip=0.0,
        p_engine=63.3 * HP,
        p_exhaust=0.0,
        p_brake=274.448 * HP,
        heat_capacity=c_j_k,
        g_convection=g_w_k,
        g_radiation=0.0,
    )


def test_gsrs_own_terms_give_gsrs_and_no_difference():
    ours = _gsrs_own_balance()
    t_gsrs = gsrs.gsrs_segment_temperature(0.06, 5.0, 30.0, 80000.0)  # 417.14 F
    m = gc.mechanisms(**WORKED, ours=ours, t_mean_f=t_gsrs, t_max_f=t_gsrs + 10.0)
    assert m["t_gsrs_f"] == pytest.approx(t_gsrs, abs=1e-9)
    assert m["t_gsrs_f"] == pytest.approx(417.14, abs=0.01)
    for term in (*gc.TERMS, "dt_power_f"):
        assert m[term] == pytest.approx(0.0, abs=1e-9), term
    assert m["t_lumped_f"] == pytest.approx(t_gsrs, abs=1e-9)
    assert m["dt_spread_f"] == pytest.approx(10.0) and m["diff_max_f"] == pytest.approx(10.0)
    # the SI read-outs: C = 0.12065 hp h/F = 583.0 kJ/K, G = 529.1 W/K, tau = 60/K1 = 18.36 min
    assert m["c_gsrs_kj_k"] == pytest.approx(0.3942 / 3.2673 * HP * 3.6 * 1.8, rel=1e-9)
    assert m["c_gsrs_kj_k"] == pytest.approx(583.0, abs=0.1)
    assert m["g_gsrs_w_k"] == pytest.approx(529.1, abs=0.1)
    assert m["tau_gsrs_min"] == pytest.approx(60.0 / 3.2673, rel=1e-9)
    assert m["p_brake_gsrs_kw"] == pytest.approx(274.448 * HP / 1e3, rel=1e-6)


def test_the_decomposition_against_a_hand_computation():
    # our side in hp: grade 383, aero 20, rolling 60, tire slip 3, engine 50, exhaust 70,
    # drums 180 (so nothing unbooked); 12 drums of 45 kg x 460 J/(kg K) = 248.4 kJ/K; 200 W/K
    ours = gc.OurBalance(
        p_grade=383.0 * HP,
        p_aero=20.0 * HP,
        p_rolling=60.0 * HP,
        p_tire_slip=3.0 * HP,
        p_engine=50.0 * HP,
        p_exhaust=70.0 * HP,
        p_brake=180.0 * HP,
        heat_capacity=248.4e3,
        g_convection=150.0,
        g_radiation=50.0,
    )
    assert ours.p_other == pytest.approx(0.0, abs=1e-6)
    t_mean = 300.0
    m = gc.mechanisms(**WORKED, ours=ours, t_mean_f=t_mean)
    # by hand, GSRS's thermal constants at 30 mph over 5 mi (1/6 h):
    x = 1.0 - math.exp(-3.2673 / 6.0)  # 0.41990
    k = x / 0.3942  # [F/hp] 1.06519
    assert k == pytest.approx(1.06519, abs=1e-5)
    assert m["dt_grade_f"] == pytest.approx(k * (383.0 - 384.0), abs=1e-6)  # -1.07 F
    assert m["dt_drag_f"] == pytest.approx(-k * (80.0 - 46.252), abs=1e-6)  # -35.95 F
    assert m["dt_engine_f"] == pytest.approx(-k * (120.0 - 63.3), abs=1e-6)  # -60.40 F
    assert m["dt_other_f"] == pytest.approx(-k * 3.0, abs=1e-6)  # -3.20 F
    t_b = 150.0 + (90.0 - 150.0 + 180.0 / 0.3942) * x  # 316.26 F
    assert m["t_gsrs_f"] + m["dt_power_f"] == pytest.approx(t_b, abs=1e-6)
    assert m["dt_power_f"] == pytest.approx(
        sum(m[t] for t in ("dt_grade_f", "dt_drag_f", "dt_engine_f", "dt_other_f")), abs=1e-9
    )
    # our heat capacity in hp h/F and conductance in hp/F
    c_o = 248.4e3 / (HP * 3600.0 * 1.8)  # 0.051407
    g_o = 200.0 / (HP * 1.8)  # 0.149002
    t_c = 150.0 + (90.0 - 150.0 + 180.0 / 0.3942) * (1.0 - math.exp(-0.3942 / 6.0 / c_o))
    t_d = 150.0 + (90.0 - 150.0 + 180.0 / g_o) * (1.0 - math.exp(-g_o / 6.0 / c_o))
    assert m["dt_capacity_f"] == pytest.approx(t_c - t_b, abs=1e-6)
    assert m["dt_cooling_f"] == pytest.approx(t_d - t_c, abs=1e-6)
    assert m["t_lumped_f"] == pytest.approx(t_d, abs=1e-6)
    assert m["dt_residual_f"] == pytest.approx(t_mean - t_d, abs=1e-6)
    # the chain closes
    total = sum(m[t] for t in gc.TERMS)
    assert m["t_gsrs_f"] + total == pytest.approx(t_mean, abs=1e-9)
    assert m["tau_min"] == pytest.approx(248.4e3 / 200.0 / 60.0)
    assert m["g_w_k"] == 200.0 and m["c_kj_k"] == pytest.approx(248.4)


def test_the_vehicle_weighs_80000_lb_with_gsrs_temperatures():
    f = gc.payload_for_weight(gc.VEHICLE, 80000.0)
    cfg = gc.vehicle_config(gc.VEHICLE, f, gc.f_to_c(90.0))
    assert cfg.gross_mass == pytest.approx(80000.0 * 0.45359237, abs=1e-6)  # 36287.4 kg
    assert 0.0 < f < 1.0
    assert cfg.brakes.ambient_temperature == pytest.approx(32.2222, abs=1e-4)
    assert cfg.endurance_brake_kind == "exhaust" and len(cfg.wheels) == 12
    # only the ambient changed; the preset itself is untouched
    base = VehicleConfig.from_preset(gc.VEHICLE, f)
    assert base.brakes.ambient_temperature == 20.0
    assert cfg.brakes.heat_capacity == base.brakes.heat_capacity
    assert np.array_equal(cfg.brake_torques, base.brake_torques)


@pytest.mark.parametrize(
    "weight, match", [(10000.0, "weight_lb"), (200000.0, "weight_lb"), (-1.0, "weight_lb")]
)
def test_a_weight_outside_the_payload_range_is_named(weight, match):
    with pytest.raises(ValueError, match=match):
        gc.payload_for_weight(gc.VEHICLE, weight)


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("gsrs_compare")
    img = out / "img"
    res = gc.run(
        grades=[0.06],
        speeds=[50.0],
        lengths_km=[0.2, 0.4],
        trace_m=100.0,
        out=str(out),
        docs_img=str(img),
        jobs=1,
    )
    return out, img, res


def test_a_tiny_cell_end_to_end(tiny):
    out, img, res = tiny
    with open(out / "gsrs_compare.csv", newline="") as fh:
        reader = csv.DictReader(fh)
        assert tuple(reader.fieldnames) == gc.COLUMNS
        rows = list(reader)
    assert [float(r["length_km"]) for r in rows] == [0.2, 0.4]
    with open(out / "gsrs_compare_trace.csv", newline="") as fh:
        trace = list(csv.DictReader(fh))
    assert tuple(trace[0]) == gc.TRACE_COLUMNS
    assert [float(r["distance_km"]) for r in trace] == [0.1, 0.2, 0.3, 0.4]
    for name in ("gsrs_compare.png", "gsrs_compare_mechanisms.png"):
        assert (out / name).stat().st_size > 1000
        assert (img / f"eval_{name}").is_file()
    text = (out / "report.md").read_text()
    assert "GSRS / our mean (diff) / our hottest (diff)" in text and "| 6 % | 50 |" in text
    for r in res["rows"]:
        assert r["outcome"] == "end" and r["brake_failed"] == "no"
        assert abs(r["mean_speed_kmh"] - 50.0) < 1.0
        t_g = gsrs.gsrs_segment_temperature(
            0.06, r["length_km"] * 1e3 / 1609.344, 50.0 / 1.609344, 80000.0
        )
        assert r["t_gsrs_f"] == pytest.approx(t_g, abs=1e-9)
        assert 150.0 < r["t_mean_f"] <= r["t_max_f"]  # 6 % needs the drums
        assert r["hottest_drum"].startswith("drive")  # the largest brake torque
        assert r["t_gsrs_f"] + sum(r[t] for t in gc.TERMS) == pytest.approx(r["t_mean_f"])
        # the books close: what they do not hold is tiny on a smooth plane
        assert abs(r["p_other_kw"]) < 0.005 * r["p_grade_kw"]
        # the measured convection is the model's h(v) A for 12 drums at the held speed
        brakes = VehicleConfig.from_preset(gc.VEHICLE).brakes
        h = convection_coefficient(r["mean_speed_kmh"] / 3.6, brakes)
        assert r["g_conv_w_k"] == pytest.approx(12 * h * brakes.cooling_area, rel=0.01)
        assert r["c_kj_k"] == pytest.approx(12 * 45.0 * 460.0 / 1e3)
    assert res["rows"][1]["t_mean_f"] > res["rows"][0]["t_mean_f"]


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"grades": [0.2]}, r"grades\[0\]"),
        ({"grades": [0.0]}, r"grades\[0\]"),
        ({"grades": []}, "grades"),
        ({"grades": [0.05, 0.05]}, "grades"),
        ({"speeds": [5.0]}, r"speeds\[0\]"),
        ({"speeds": ["fast"]}, r"speeds\[0\]"),
        ({"lengths_km": [0.0]}, r"lengths_km\[0\]"),
        ({"lengths_km": [50.0]}, r"lengths_km\[0\]"),
        ({"weight_lb": 5000.0}, "weight_lb"),
        ({"t0_f": 5000.0}, "t0_f"),
        ({"ambient_f": 200.0}, "ambient_f"),
        ({"trace_m": 1.0}, "trace_m"),
        ({"vehicle": "no_such_truck"}, "no_such_truck"),
        ({"jobs": 0}, "jobs"),
    ],
)
def test_bad_input_is_named_before_any_run(tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        gc.run(out=str(tmp_path / "out"), **kwargs)


def test_out_must_be_a_directory(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ValueError, match="out"):
        gc.run(grades=[0.06], speeds=[50.0], lengths_km=[0.1], out=str(f))


def test_the_command_is_registered_and_parses_its_options():
    assert cli.COMMANDS["gsrs-compare"][0] == "truckgym.eval.gsrs_compare"
    args = cli.build_parser().parse_args(
        [
            "gsrs-compare",
            "--grades",
            "0.05",
            "0.07",
            "--speeds",
            "40",
            "--lengths-km",
            "3",
            "--weight-lb",
            "70000",
            "--t0-f",
            "120",
            "--ambient-f",
            "80",
            "--docs-img",
            "d",
            "--jobs",
            "1",
            "--out",
            "o",
        ]
    )
    assert args.grades == [0.05, 0.07] and args.speeds == [40.0] and args.lengths_km == [3.0]
    assert (args.weight_lb, args.t0_f, args.ambient_f) == (70000.0, 120.0, 80.0)
    assert (args.docs_img, args.jobs, args.out) == ("d", 1, "o")
    d = cli.build_parser().parse_args(["gsrs-compare"])
    assert d.grades is None and d.vehicle == gc.VEHICLE and d.trace_m == gc.TRACE_M


@pytest.mark.slow
def test_grade_and_length_heat_the_drums_and_the_lumped_model_follows(tmp_path):
    # 2 runs of 2 km at 50 km/h (about a minute on the shared 2-core machine)
    res = gc.run(
        grades=[0.04, 0.08],
        speeds=[50.0],
        lengths_km=[1.0, 2.0],
        trace_m=500.0,
        out=str(tmp_path),
        jobs=2,
    )
    by = {(r["grade"], r["length_km"]): r for r in res["rows"]}
    for g in (0.04, 0.08):
        assert by[(g, 2.0)]["t_mean_f"] > by[(g, 1.0)]["t_mean_f"]
    for length in (1.0, 2.0):
        assert by[(0.08, length)]["t_mean_f"] > by[(0.04, length)]["t_mean_f"]
        assert by[(0.08, length)]["t_gsrs_f"] > by[(0.04, length)]["t_gsrs_f"]
    for r in res["rows"]:
        assert abs(r["mean_speed_kmh"] - 50.0) < 1.0
        # one lumped brake with our power, capacity and conductance is our drums' mean
        assert abs(r["dt_residual_f"]) < 5.0
        assert r["p_brake_kw"] > 0.0


def test_the_parts_names_are_re_exported():
    from truckgym.eval import gsrs_compare_mechanisms, gsrs_compare_report, gsrs_compare_sim

    assert gc.simulate is gsrs_compare_sim.simulate and gc.held is gsrs_compare_sim.held
    assert gc.mechanisms is gsrs_compare_mechanisms.mechanisms
    assert gc.write_outputs is gsrs_compare_report.write_outputs
    assert gc.COLUMNS is gsrs_compare_report.COLUMNS and gc.TERMS is gsrs_compare_mechanisms.TERMS
