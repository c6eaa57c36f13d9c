"""``truckgym r13``: UN ECE R13 Type II and II-A of every preset (short runs; the full 6 km in
the slow test)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from truckgym import cli
from truckgym.envs.vehicle.config import VehicleConfig
from truckgym.envs.vehicle.driveline import RPM
from truckgym.eval import r13
from truckgym.eval import report as rp

PRESETS = ("rigid_6x4_retarder", "rigid_6x4_exhaust")


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    out = tmp_path_factory.mktemp("r13")
    return r13.run(vehicles=list(PRESETS), length_m=300.0, out=str(out), jobs=1), out


def test_the_short_table_has_its_columns_rows_and_report(short):
    res, out = short
    rows = rp.read_csv(out / "r13.csv")
    assert list(rows[0]) == list(r13.COLUMNS)
    assert [r["vehicle"] for r in rows] == list(PRESETS)
    drums = rp.read_csv(out / "r13_drums.csv")
    assert [(d["vehicle"], d["axle"]) for d in drums] == [
        (v, a) for v in PRESETS for a in ("front", "middle", "rear")
    ]
    text = (out / "r13.md").read_text()
    assert "| " + " | ".join(r13.HEADERS) + " |" in text and "not R13's 6 km" in text
    for r in res["rows"]:
        assert r["length_m"] == 300.0 and r["payload"] == 1.0
        assert r["iia_passes"] in ("yes", "no")
        assert r["iia_outcome"] in ("holds", "slower", "faster", "runaway")
        for k in ("service", "endurance", "engine"):
            assert 0.0 <= r[f"ii_share_{k}"] <= 1.0
        assert r["ii_share_sum"] == pytest.approx(1.0, abs=0.01)  # the books close
        assert r["iia_energy_sum"] == pytest.approx(1.0, abs=0.01)
        assert all(math.isfinite(t) for t in r["_drums"].values())


def _hand_available_force(cfg) -> tuple[float, int]:
    """Engine drag + endurance brake at 30 km/h, lever 1, by hand from the part files: the
    lowest gear with the engine at or below engine_brake_max_speed, motoring torque and
    exhaust-brake torque at the flywheel through the gear (divided by the efficiencies: the
    wheels drive the engine), the retarder's torque T_max min(1, (w_p / w_knee)^2, P / (T w_p))
    on the prop shaft through the final drive."""
    d, e = cfg.driveline, cfg.endurance
    r0, k = cfg.body.wheel_radius_unloaded, cfg.body.tire_vertical[0]
    radius = float(np.mean([r0 - fz / k / 3.0 for fz in cfg.static_wheel_loads()]))
    w_wheel = 30.0 / 3.6 / radius  # [rad/s]
    i0 = d.final_drive_ratio
    gear = next(
        g
        for g, r in enumerate(d.gear_ratios, 1)
        if w_wheel * r * i0 <= d.engine_brake_max_speed * RPM
    )
    ratio = d.gear_ratios[gear - 1] * i0
    n_e = w_wheel * ratio / RPM  # [rpm]
    t_engine = -np.interp(n_e, d.engine_speed_points, d.motoring_torque)  # [N m] braking
    if e.kind == "exhaust":
        t_engine += np.interp(n_e, e.engine_speed_points, e.torque)
    eta = d.gear_efficiencies[gear - 1] * d.final_drive_efficiency
    torque = t_engine * ratio / eta  # [N m] at the wheels, all driven wheels
    if e.kind == "retarder":
        w_p = w_wheel * i0
        t_sh = e.max_torque * min(1.0, (w_p / (e.knee_speed * RPM)) ** 2)
        t_sh = min(t_sh, e.max_power / w_p)
        torque += t_sh * i0 / d.final_drive_efficiency
    return torque / radius, gear


@pytest.mark.parametrize("name", PRESETS)
def test_the_closed_form_type_iia_decision_matches_a_hand_computation(name):
    cfg = VehicleConfig.from_preset(name, 1.0)
    got = r13.type_iia_closed_form(name, 1.0)
    force, gear = _hand_available_force(cfg)
    assert got["available"] == pytest.approx(force, rel=1e-9) and got["gear"] == gear
    m, g, v = cfg.gross_mass, cfg.road_loads.gravity, 30.0 / 3.6
    th = math.atan(0.07)
    need = (
        m * g * math.sin(th)
        - cfg.wheel.rolling_resistance * m * g * math.cos(th)
        - 0.5 * cfg.road_loads.air_density * cfg.road_loads.drag_area * v * v
    )
    assert got["required"] == pytest.approx(need, rel=1e-12)
    assert got["passes"] is bool(force >= need)


def test_the_presets_closed_form_figures():
    """The numbers docs/vehicle.md quotes (25 t laden, 13.23 kN needed on 7 % at 30 km/h)."""
    ret = r13.type_iia_closed_form("rigid_6x4_retarder")
    exh = r13.type_iia_closed_form("rigid_6x4_exhaust")
    assert ret["required"] == pytest.approx(13230.0, abs=1.0) == exh["required"]
    assert ret["available"] == pytest.approx(21679.0, abs=1.0) and ret["passes"]
    assert exh["available"] == pytest.approx(11384.0, abs=1.0) and not exh["passes"]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"vehicles": ["no_such_truck"]}, "vehicle"),
        ({"vehicles": ["missing.toml"]}, "vehicle"),
        ({"vehicles": []}, "vehicles"),
        ({"vehicles": [3]}, "vehicles"),
        ({"payload": 1.6}, "payload"),
        ({"payload": "heavy"}, "payload"),
        ({"length_m": 0.0}, "length_m"),
        ({"length_m": math.nan}, "length_m"),
        ({"length_m": "far"}, "length_m"),
    ],
)
def test_bad_input_is_named_before_any_run(tmp_path, kwargs, match):
    with pytest.raises(ValueError, match=match):
        r13.run(out=str(tmp_path), jobs=1, **kwargs)
    assert not (tmp_path / "r13.csv").exists()


def test_out_must_be_a_directory(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ValueError, match="out"):
        r13.run(vehicles=["rigid_6x4_exhaust"], length_m=100.0, out=str(f), jobs=1)


def test_a_bad_test_name_is_refused():
    with pytest.raises(ValueError, match="test must be one of"):
        r13.simulate(r13.R13Case("rigid_6x4_exhaust", 1.0, "III"))


def test_the_command_is_registered_and_parses_its_options():
    assert cli.COMMANDS["r13"][0] == "truckgym.eval.r13"
    args = cli.build_parser().parse_args(
        [
            "r13",
            "--vehicles",
            "rigid_6x4_exhaust",
            "docs/examples/my_rigid_6x4.toml",
            "--payload",
            "1.2",
            "--length-m",
            "300",
            "--out",
            "x",
        ]
    )
    assert args.vehicles == ["rigid_6x4_exhaust", "docs/examples/my_rigid_6x4.toml"]
    assert args.payload == 1.2 and args.length_m == 300.0 and args.out == "x"
    assert cli.build_parser().parse_args(["r13"]).vehicles is None  # every preset


@pytest.mark.slow
def test_the_full_6_km_runs(tmp_path):
    """R13's 6 km for both presets: the retarder holds 30 km/h on 7 % within 1 km/h on its
    lever alone; every simulated II-A agrees with its closed-form decision; the Type II energy
    shares sum to 1 within 1 % (the books close)."""
    res = r13.run(vehicles=list(PRESETS), out=str(tmp_path), jobs=2)
    rows = {r["vehicle"]: r for r in res["rows"]}
    ret = rows["rigid_6x4_retarder"]
    assert ret["iia_outcome"] == "holds" and ret["iia_distance_m"] >= 6000.0
    assert abs(ret["iia_end_speed_kmh"] - 30.0) < 1.0
    for r in rows.values():
        holds = r["iia_outcome"] in ("holds", "slower")
        assert holds is (r["iia_passes"] == "yes"), r
        assert r["ii_share_sum"] == pytest.approx(1.0, abs=0.01), r
        assert r["iia_energy_sum"] == pytest.approx(1.0, abs=0.01), r
        assert abs(r["ii_mean_speed_kmh"] - 30.0) < 1.0  # Type II at its 30 km/h
        assert r["ii_drum_max_c"] < 455.0  # no brake failure


def test_the_descent_is_the_cruise_descent_re_exported():
    from truckgym.eval import cruise_descent

    assert r13.descend is cruise_descent.descend and r13.DescentCase is cruise_descent.DescentCase
    assert r13.HOLD_WINDOW_M == cruise_descent.HOLD_WINDOW_M == 1000.0
