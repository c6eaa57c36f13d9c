"""The vehicle benchmark runs end to end through run() (tiny step count)."""

from __future__ import annotations

import pickle
import subprocess
import sys

import pytest

from truckgym import cli
from truckgym.envs.vehicle import bench
from truckgym.envs.vehicle.config import VehicleConfig

CASES = {"bare multibody", "lugre", "lugre_lumped", "magic_formula", "bullet", "vehicle (lugre)"}


#: ``bench.run(**kwargs)`` in a new interpreter, on the benchmark's road at 250 m of grade
#: instead of 2 km; prints the pickled result
_CHILD = """
import pickle, sys
import truckgym.envs.roads as roads
full = roads.straight_grade
roads.straight_grade = lambda length, *args, **kwargs: full(250.0, *args, **kwargs)
from truckgym.envs.vehicle import bench
sys.stdout.buffer.write(pickle.dumps(bench.run(**pickle.loads(sys.stdin.buffer.read()))))
"""


def _bench(**kwargs) -> dict:
    """``bench.run(**kwargs)`` where its memory goes away: every case has its own PyBullet
    client with the road's terrain, and PyBullet never frees a mesh (the 18 cases of
    ``vehicle="all"`` left 2.5 GB in the test process). These tests time a few steps near
    station 100, on the lead-in, so the shorter grade changes none of what they check."""
    out = subprocess.run(
        [sys.executable, "-c", _CHILD], input=pickle.dumps(kwargs), capture_output=True, check=False
    )
    assert out.returncode == 0, out.stderr.decode()[-3000:]
    return pickle.loads(out.stdout)


def test_vehicle_bench_reports_every_case():
    res = _bench(steps=6, rounds=2)
    assert set(res) == CASES
    assert all(r["us_per_step"] > 0 and r["real_time_factor"] > 0 for r in res.values())
    assert all(r["us_median"] >= r["us_per_step"] for r in res.values())
    assert res["bare multibody"]["x_floor"] == 1.0
    assert {r["vehicle"] for r in res.values()} == {"rigid_6x4_retarder"}  # the default


def test_vehicle_bench_of_one_preset_keeps_the_case_names():
    res = _bench(steps=2, rounds=1, vehicle="rigid_6x4_exhaust", payload=0.5)
    assert set(res) == CASES
    assert {r["vehicle"] for r in res.values()} == {"rigid_6x4_exhaust"}


def test_vehicle_bench_of_all_presets_times_them_in_one_run():
    res = _bench(steps=2, rounds=1, vehicle="all")
    names = VehicleConfig.presets()
    assert set(res) == {f"{n}: {c}" for n in names for c in CASES}
    for n in names:  # each vehicle against its own bare multibody
        assert res[f"{n}: bare multibody"]["x_floor"] == 1.0
        assert res[f"{n}: lugre"]["vehicle"] == n
    ref = names[0]
    assert all(res[f"{ref}: {c}"]["x_reference"] == 1.0 for c in CASES)
    assert all(r["x_reference"] > 0 for r in res.values())


def test_vehicle_bench_arguments():
    args = cli.build_parser().parse_args(["bench-vehicle", "--vehicle", "all", "--steps", "3"])
    assert args.vehicle == "all" and args.steps == 3 and args.payload == 1.0
    assert cli.build_parser().parse_args(["bench-vehicle"]).vehicle == "rigid_6x4_retarder"
    with pytest.raises(ValueError, match="vehicle must be one of"):
        bench.run(steps=1, rounds=1, vehicle="rigid_8x4")
    with pytest.raises(ValueError, match="payload"):
        bench.run(steps=1, rounds=1, payload=2.0)
