"""truckgym learnt-limits on the long-downgrade world (a ``descent`` policy): the rule "tracks"
on synthetic margins, the references (JTG, GSRS, the sweep's constant-speed limit), the checks
of the arguments (fast), a stand-in policy on one short descent (fast) and a tiny untrained PPO
on LongDownhill-v1 end to end (slow)."""

from __future__ import annotations

import csv
import dataclasses
import math

import gymnasium
import numpy as np
import pytest

from truckgym.agents import policy
from truckgym.agents.baselines import GSRSRule
from truckgym.envs.observation import DESCENT_FEATURE_NAMES, N_FEATURES
from truckgym.eval import learnt_descent as ld
from truckgym.eval import learnt_limits as ll
from truckgym.eval import learnt_references as lr
from truckgym.eval import report as rp
from truckgym.eval.learnt_margins import tracks
from truckgym.eval.slope_table import CELL_COLUMNS

VEHICLE = "rigid_6x4_exhaust"


def test_tracks_names_the_smallest_positive_relative_margin():
    t = tracks({"comfort": 0.5, "brake": 0.10, "stop": 0.13})
    assert t == {"tracks": "brake+stop", "tracks_rel_margin": 0.10, "exceeded": ""}
    assert tracks({"comfort": 0.5, "brake": 0.10, "stop": 0.13}, 0.0)["tracks"] == "brake"
    t = tracks({"comfort": 0.3, "brake": -0.05, "stop": math.nan})  # brake over 260 C
    assert t["tracks"] == "comfort" and t["exceeded"] == "brake"
    t = tracks({"comfort": 0.0, "brake": -0.2})  # at the limit counts as exceeded
    assert t["tracks"] == "none" and math.isnan(t["tracks_rel_margin"])
    assert t["exceeded"] == "comfort;brake"
    with pytest.raises(ValueError, match="tracks_tolerance"):
        tracks({}, -0.1)


def _cell(slope, speed, failed=(), length=None):
    ok = {c: c not in failed for c in ("comfort", "brake", "runaway", "stop", "stability")}
    return {
        "slope_pct": slope,
        "speed_kmh": speed,
        "outcome": "failed" if "brake" in failed else "completed",
        "reason": "brake_failure" if "brake" in failed else "emergency_stop",
        "failed_criteria": ";".join(failed),
        **{f"{c}_ok": v for c, v in ok.items()},
        **{f"{c}_margin": (-1.0 if not v else 100.0 - speed) for c, v in ok.items()},
        "a_v": 0.5,
        "descent_length_m": 100.0 * 50.0 / slope if length is None else length,
        "vehicle": VEHICLE,
        "payload": 1.0,
    }


def _sweep_csv(path, cells):
    return rp.write_csv(path, cells, CELL_COLUMNS)


def test_references_jtg_gsrs_and_the_constant_speed_limit(tmp_path):
    assert lr.jtg_design_speed(5.0) == 80.0 and lr.jtg_design_speed(4.5) == 80.0
    assert lr.jtg_design_speed(9.0) == 20.0 and math.isnan(lr.jtg_design_speed(10.0))
    assert lr.gsrs_speed(6.0, 5000.0, 40000.0) == GSRSRule.gsrs_speed(0.06, 5000.0, 40000.0)
    assert lr.gsrs_speed(10.0, 6000.0, 49000.0) < lr.gsrs_speed(4.0, 6000.0, 49000.0)
    cells = [_cell(8, 40), _cell(8, 60), _cell(8, 80, ("stop",)), _cell(8, 100, ("brake",))]
    cells += [_cell(10, 40, ("brake", "stop")), _cell(10, 60, ("brake",))]
    path = _sweep_csv(tmp_path / "s.csv", cells)
    rows = lr.read_sweeps([path])
    lim = lr.speed_limit(lr.sweep_cells(rows, VEHICLE, 1.0, 8.0))
    assert (lim["limit_kmh"], lim["limit_bound"], lim["limit_binding"]) == (60.0, "=", "stop")
    assert lim["limit_brake_margin"] == pytest.approx(40.0)  # the cell at 60 km/h
    lim = lr.speed_limit(lr.sweep_cells(rows, VEHICLE, 1.0, 10.0))
    assert (lim["limit_kmh"], lim["limit_bound"], lim["limit_binding"]) == (40.0, "<", "brake;stop")
    assert lr.speed_limit([])["limit_bound"] == ""  # no cells of that vehicle: NaN
    assert lr.sweep_cells(rows, VEHICLE, 0.5, 8.0) == []
    ref = lr.references(rows, VEHICLE, 1.0, 8.0, length_m=625.0, mass_kg=25000.0)
    assert ref["limit_kmh"] == 60.0 and ref["jtg_kmh"] == 30.0 and ref["gsrs_kmh"] > 0.0
    with pytest.raises(ValueError, match=r"sweep .* 625 m descent .* these runs 2000 m"):
        lr.references(rows, VEHICLE, 1.0, 8.0, length_m=2000.0, mass_kg=25000.0)
    (tmp_path / "bad.csv").write_text("slope_pct,speed_kmh\n4,40\n")
    with pytest.raises(ValueError, match=r"sweep .*missing"):
        lr.read_sweeps([tmp_path / "bad.csv"])


def test_the_limit_is_the_faster_of_the_gear_choices_swept(tmp_path):
    # auto gear: 60 km/h on 8 % (brake fails at 80); low gear: 80 (brake fails at 100)
    auto = [_cell(8, 40), _cell(8, 60), _cell(8, 80, ("brake",)), _cell(8, 100, ("brake",))]
    auto += [_cell(10, 40), _cell(10, 60, ("brake",))]
    low = [{**c, "gear": "low"} for c in (_cell(8, 40), _cell(8, 60), _cell(8, 80))]
    low += [{**_cell(8, 100, ("brake",)), "gear": "low"}]
    low += [{**_cell(10, 40, ("brake",)), "gear": "low"}, {**_cell(10, 60), "gear": "low"}]
    # a CSV of before the gear column (none at all) reads as the auto gear
    old = tuple(c for c in CELL_COLUMNS if c != "gear")
    rows = lr.read_sweeps([rp.write_csv(tmp_path / "a.csv", auto, old)])
    assert "gear" not in rows[0] and lr.cell_gear(rows[0]) == "auto"
    rows += lr.read_sweeps([_sweep_csv(tmp_path / "l.csv", low)])
    assert {lr.cell_gear(r) for r in rows} == {"auto", "low"}
    ref = lr.references(rows, VEHICLE, 1.0, 8.0, length_m=625.0, mass_kg=25000.0)
    assert (ref["limit_kmh"], ref["limit_bound"], ref["limit_gear"]) == (80.0, "=", "low")
    assert (ref["limit_auto_kmh"], ref["limit_low_kmh"]) == (60.0, 80.0)
    assert (ref["limit_auto_bound"], ref["limit_low_bound"]) == ("=", "=")
    assert ref["limit_binding"] == "brake"  # at the low gear's first refused speed
    assert ref["limit_brake_margin"] == pytest.approx(20.0)  # the low gear's cell at 80 km/h
    # 10 %: the low gear refuses its slowest speed, the auto gear passes it: auto's 40 wins
    ref = lr.references(rows, VEHICLE, 1.0, 10.0, length_m=500.0, mass_kg=25000.0)
    assert (ref["limit_kmh"], ref["limit_bound"], ref["limit_gear"]) == (40.0, "=", "auto")
    assert (ref["limit_low_kmh"], ref["limit_low_bound"]) == (40.0, "<")
    # an auto sweep alone: its limit, no low-gear one
    only = lr.references(rows[: len(auto)], VEHICLE, 1.0, 8.0, length_m=625.0, mass_kg=25000.0)
    assert only["limit_gear"] == "auto" and math.isnan(only["limit_low_kmh"])
    none = lr.references(None, VEHICLE, 1.0, 8.0, length_m=625.0, mass_kg=25000.0)
    assert none["limit_gear"] == "" and none["limit_low_bound"] == ""


def test_a_limit_on_the_grid_beats_none_whatever_the_grids(tmp_path):
    # auto swept 40, 60 and refused both ("< 40"); low swept 20, 30, 40 and holds 30: the low
    # gear's 30 is a limit, the auto gear's "< 40" is none, though 40 > 30
    auto = [_cell(6, 40, ("brake",)), _cell(6, 60, ("brake",))]
    low = [{**_cell(6, v), "gear": "low"} for v in (20, 30)]
    low += [{**_cell(6, 40, ("brake",)), "gear": "low"}]
    rows = lr.read_sweeps([_sweep_csv(tmp_path / "s.csv", auto + low)])
    ref = lr.references(rows, VEHICLE, 1.0, 6.0, length_m=100.0 * 50.0 / 6, mass_kg=25000.0)
    assert (ref["limit_kmh"], ref["limit_bound"], ref["limit_gear"]) == (30.0, "=", "low")
    # at the same speed a ">=" (may be faster) wins over an "="
    auto = [_cell(6, 20), _cell(6, 30)]  # ">= 30": the grid's fastest passed
    low = [{**_cell(6, v), "gear": "low"} for v in (20, 30)]
    low += [{**_cell(6, 40, ("stop",)), "gear": "low"}]  # "= 30"
    rows = lr.read_sweeps([_sweep_csv(tmp_path / "t.csv", auto + low)])
    ref = lr.references(rows, VEHICLE, 1.0, 6.0, length_m=100.0 * 50.0 / 6, mass_kg=25000.0)
    assert (ref["limit_kmh"], ref["limit_bound"], ref["limit_gear"]) == (30.0, ">=", "auto")
    # a gear the slope table does not know is refused, naming the field
    bad = _sweep_csv(tmp_path / "bad.csv", [{**_cell(6, 20), "gear": "top"}])
    with pytest.raises(ValueError, match="gear must be one of"):
        lr.read_sweeps([bad])


class Descent:  # stands in for an SB3 model of LongDownhill-v1: 50 km/h, lever half, hold gear
    action_space = gymnasium.spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
    observation_space = gymnasium.spaces.Box(
        -np.inf, np.inf, (N_FEATURES + len(DESCENT_FEATURE_NAMES),), np.float32
    )
    calls = 0

    def predict(self, obs, deterministic=True):
        Descent.calls += 1
        return np.array([-0.2, 0.0, 0.0], dtype=np.float32), None


@pytest.fixture
def stand_in(tmp_path, monkeypatch):
    (tmp_path / "model.zip").write_bytes(b"stand-in")
    (tmp_path / "config.yaml").write_text(
        "algo: ppo\nenv: truckgym/LongDownhill-v1\naction_repeat: 10\nenv_kwargs:\n"
        "  action_mode: descent\n  observation: descent\n"
        "  vehicle_choices: [rigid_6x4_exhaust, rigid_6x4_retarder]\n"
        "  payload_range: [0.5, 1.3]\n  height_difference_range: [150, 600]\n"
    )
    monkeypatch.setattr(policy, "load_model", lambda path, algo: Descent())
    monkeypatch.setattr(ll, "_LOADED", {})
    return tmp_path


def test_the_world_arguments_are_checked(stand_in, tmp_path):
    out = str(tmp_path / "o")
    with pytest.raises(ValueError, match=r"height_difference / slope = 250 m .* \[500, 40000\]"):
        ll.run(model=str(stand_in), height_difference=10.0, slopes=[4.0], out=out)
    with pytest.raises(ValueError, match="height_difference"):
        ll.run(model=str(stand_in), height_difference=5000.0, out=out)
    with pytest.raises(ValueError, match="height_difference"):  # 300 m at 0.5 %: 60 km
        ll.run(model=str(stand_in), slopes=[0.5], out=out)
    with pytest.raises(ValueError, match="vehicles"):
        ll.run(model=str(stand_in), vehicles=["no_such_truck"], out=out)
    with pytest.raises(ValueError, match="payloads"):
        ll.run(model=str(stand_in), payloads=[2.0], out=out)
    with pytest.raises(ValueError, match="tracks_tolerance"):
        ll.run(model=str(stand_in), vehicles=[VEHICLE], tracks_tolerance=-1.0, out=out)
    with pytest.raises(ValueError, match="sweep"):
        ll.run(model=str(stand_in), vehicles=[VEHICLE], sweep=[str(tmp_path / "no.csv")], out=out)
    (stand_in / "config.yaml").write_text("algo: ppo\nenv_kwargs:\n  action_mode: target_speed\n")
    with pytest.raises(ValueError, match="vehicles need a policy of the long-downgrade world"):
        ll.run(model=str(stand_in), vehicles=[VEHICLE], out=out)


def test_tasks_run_longest_descent_first(stand_in):
    p = ll.with_action_mode(ll.resolve_policy(str(stand_in), None))
    t = ld.descent_table(vehicles=[VEHICLE, "rigid_6x4_retarder"], slopes=[10.0, 4.0, 6.0])
    t = dataclasses.replace(t, seeds=1)
    tasks = ld.tasks_of(p, t)
    assert [k.slope_pct for k in tasks] == [4.0, 4.0, 6.0, 6.0, 10.0, 10.0]
    assert {dict(k.policy.env_kwargs)["vehicle"] for k in tasks[:2]} == set(t.vehicles)
    kw = dict(tasks[0].policy.env_kwargs)
    assert "vehicle_choices" not in kw and "payload_range" not in kw and kw["payload"] == 1.0
    assert tasks[0].descent_length == pytest.approx(7500.0)


def test_a_stand_in_policy_on_a_short_descent(stand_in, tmp_path):
    cells = [_cell(10, 40), _cell(10, 60, ("stop",))]
    sweep = _sweep_csv(tmp_path / "sweep.csv", cells)
    Descent.calls = 0
    res = ll.run(
        model=str(stand_in),
        vehicles=[VEHICLE],
        slopes=[10.0],
        height_difference=50.0,  # a 500 m descent
        seeds=1,
        jobs=1,
        sweep=[str(sweep)],
        out=str(tmp_path / "out"),
    )
    (row,) = res["grades"]
    (run,) = res["runs"]
    assert 0 < Descent.calls <= math.ceil(run["sim_time_s"]) + 1  # actions held 1 s
    assert run["reason"] == "emergency_stop" and run["outcome"] == "completed"
    assert run["descent_length_m"] == pytest.approx(500.0)
    assert 40.0 <= row["settled_median_kmh"] <= 60.0  # asks for 50 km/h
    assert 1.0 <= row["gear_median"] <= 12.0 and row["endurance_level"] >= 0.5  # lever floor
    assert row["endurance_capacity_kw"] > 0.0
    assert row["limit_kmh"] == 40.0 and row["limit_binding"] == "stop"
    assert row["policy_minus_limit_kmh"] == pytest.approx(row["settled_median_kmh"] - 40.0)
    assert math.isnan(row["jtg_kmh"]) and row["gsrs_kmh"] > 0.0  # 10 %: steeper than JTG's
    assert row["brake_rel_margin"] == pytest.approx(row["brake_margin"] / 260.0)
    assert math.isfinite(row["stop_margin"])
    rel = {c: row[f"{c}_rel_margin"] for c in ("comfort", "brake", "stop")}
    assert row["tracks"] == tracks(rel, 0.05)["tracks"]
    for path, cols in ((res["csv"], ld.DESCENT_COLUMNS), (res["runs_csv"], ld.DESCENT_RUN_COLUMNS)):
        with open(path, newline="") as fh:
            assert tuple(csv.DictReader(fh).fieldnames) == cols
    text = res["report"].read_text()
    assert f"## {VEHICLE}, payload 1" in text and "**Tracks**" in text and "| 10 | 500 |" in text
    assert res["figures"]["descent"].is_file() and res["figures"]["descent"].stat().st_size > 0


@pytest.mark.slow
def test_a_tiny_ppo_model_of_the_descent_world_end_to_end(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    def make():
        return gymnasium.make("truckgym/LongDownhill-v1", slope=0.1, height_difference=50.0)

    venv = VecNormalize(DummyVecEnv([make]))
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(256)
    model.save(tmp_path / "model.zip")
    venv.save(str(tmp_path / "vecnormalize.pkl"))
    venv.close()
    res = ll.run(
        model=str(tmp_path / "model.zip"),  # no config: the (3,) actions say "descent"
        vehicles=[VEHICLE],
        slopes=[8.0, 10.0],
        height_difference=50.0,
        seeds=1,
        jobs=1,
        out=str(tmp_path / "out"),
    )
    assert [r["slope_pct"] for r in res["grades"]] == [8.0, 10.0]
    for r in res["runs"]:
        assert r["vehicle"] == VEHICLE and r["reason"]
        if r["outcome"] == "completed":
            assert 10.0 <= r["settled_speed_kmh"] <= 110.0  # the target-speed action range
            assert 1.0 <= r["settled_gear"] <= 12.0
    assert all(r["tracks"] for r in res["grades"])
    assert "vecnormalize.pkl" in res["report"].read_text()
    assert res["figures"]["descent"].is_file()
