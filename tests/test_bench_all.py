"""``truckgym bench-all``: the ratios come from the benchmarks' own figures of one run, and the
verdicts follow the targets. The benchmarks themselves are replaced by fixed figures here (their
timing is not a test's business); tests/vehicle and tests/envs run the real ones."""

from __future__ import annotations

import pytest

from truckgym import bench_all
from truckgym.envs import bench as env_bench
from truckgym.envs.vehicle import bench as vehicle_bench

VEHICLE = {
    "bare multibody": 20.0,
    "lugre": 60.0,
    "lugre_lumped": 66.0,
    "magic_formula": 120.0,
    "bullet": 900.0,
    "vehicle (lugre)": 80.0,
}  # [us] per physics step


@pytest.fixture
def fake_benchmarks(monkeypatch):
    monkeypatch.setattr(
        vehicle_bench, "run", lambda steps: {k: {"us_per_step": v} for k, v in VEHICLE.items()}
    )
    single = {
        "us_per_step": 1800.0,
        "steps_per_s": 1e6 / 1800.0,
        "steps_per_s_median": 1e6 / 2000.0,
        "physics_steps_per_env_step": 24,
    }
    monkeypatch.setattr(
        env_bench,
        "run",
        lambda steps, vec_steps, resets: {
            "single": single,
            "vec2_steps_per_s": 900.0,
            "vec2_steps_per_s_median": 800.0,
        },
    )


def test_ratios_are_taken_within_the_run(fake_benchmarks, tmp_path):
    out = tmp_path / "bench.md"
    table = bench_all.run(out=str(out), no_slope_table=True)
    assert table["lugre / bare"][0] == pytest.approx(3.0)
    assert table["vehicle step (lugre, whole) / bare"][0] == pytest.approx(4.0)
    assert table["magic_formula / lugre"][0] == pytest.approx(2.0)
    assert table["env step / floor"][0] == pytest.approx(1800.0 / (24 * 20.0))  # 3.75
    assert table["SubprocVecEnv of 2 / one env"][0] == pytest.approx(900.0 * 1800.0 / 1e6)
    assert table["SubprocVecEnv of 2 / one env, median rounds"][0] == pytest.approx(1.6)
    assert table["lugre_lumped / lugre"][1].endswith("met")  # 1.1 <= 1.5
    assert table["env step / floor"][1].endswith("not met")
    assert table["SubprocVecEnv of 2 / one env"][1].endswith("not met")  # 1.62 < 1.7
    text = out.read_text()
    assert "cores; load average" in text and "| env step / floor | 3.75 |" in text
    assert "slope-table" not in text


def test_bad_step_counts_are_named(fake_benchmarks, tmp_path):
    with pytest.raises(ValueError, match="steps and env_steps"):
        bench_all.run(out=str(tmp_path / "b.md"), steps=1, no_slope_table=True)
