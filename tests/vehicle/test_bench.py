"""The vehicle benchmark runs end to end through run() (tiny step count)."""

from __future__ import annotations

from truckgym.envs.vehicle import bench


def test_vehicle_bench_reports_every_case():
    res = bench.run(steps=6, rounds=2)
    assert set(res) == {
        "bare multibody", "lugre", "lugre_lumped", "magic_formula", "bullet", "vehicle (lugre)"
    }
    assert all(r["us_per_step"] > 0 and r["real_time_factor"] > 0 for r in res.values())
    assert all(r["us_median"] >= r["us_per_step"] for r in res.values())
    assert res["bare multibody"]["x_floor"] == 1.0
