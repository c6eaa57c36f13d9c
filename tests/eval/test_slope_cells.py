"""The slope table's cells with the two gear choices (slow: two real runs): the gear each holds
down the descent is the one of the steady model, and the full run's hottest drum agrees with
the reduced heat-balance model of the same gear."""

from __future__ import annotations

import pytest

from truckgym.envs.vehicle.config import VehicleConfig
from truckgym.envs.vehicle.descent import vehicle_driveline
from truckgym.eval.slope_cells import CellRun, run_cell

SLOPE, SPEED = 7.0, 60.0  # [%], [km/h]: a grade and speed where the two gears differ


@pytest.fixture(scope="module")
def rows():
    common = {
        "slope_pct": SLOPE,
        "speed_kmh": SPEED,
        "seed": 0,
        "roughness_class": "B",
        "adhesion": "dry_asphalt",
        "tire_model": "lugre",
        "control_hz": 5.0,
        "physics_hz": 240.0,
        "vehicle": "rigid_6x4_exhaust",
        "payload": 1.0,
        "descent_length": 2000.0,
        "criteria": ("brake", "comfort"),
    }
    return {g: run_cell(CellRun(**common, gear=g)) for g in ("auto", "low")}


@pytest.mark.slow
def test_each_gear_choice_holds_the_gear_of_the_steady_model(rows):
    line = vehicle_driveline(VehicleConfig.coerce("rigid_6x4_exhaust", 1.0))
    v = SPEED / 3.6
    for gear, low in (("auto", False), ("low", True)):
        r = rows[gear]
        assert r["outcome"] == "completed", r["reason"]
        assert r["descent_gear"] == line.max_retarding_force(v, 1.0, low_gear=low)[1]
        assert r["mean_downhill_speed_kmh"] == pytest.approx(SPEED, abs=1.5)
    assert rows["low"]["descent_gear"] < rows["auto"]["descent_gear"]


@pytest.mark.slow
def test_the_low_gear_drives_cooler_and_both_agree_with_the_reduced_model(rows):
    ambient = VehicleConfig.coerce("rigid_6x4_exhaust", 1.0).brakes.ambient_temperature
    for r in rows.values():
        rise = r["reduced_model_temperature_c"] - ambient  # [K]
        # the reduced model is the steady heat balance of the same descent at exactly the
        # target speed with the full-pedal torque split; the full run's speed ripple, dynamic
        # load split and tire losses: measured 8.8 and 9.5 % of the rise here (10.3 and 7.9 C),
        # 3-4 % on 4.3 km of 7 %
        # and always on one side: the run is cooler (docs/eval.md: on every cell that brakes)
        bias = r["reduced_model_temperature_c"] - r["max_brake_temperature_c"]  # [K]
        assert 0.0 < bias <= 0.12 * rise
    # that bias is common to both gears: the cooling the low gear buys (32.1 C; reduced model
    # 34.5 C) agrees closer, 7 %
    full = rows["auto"]["max_brake_temperature_c"] - rows["low"]["max_brake_temperature_c"]
    reduced = (
        rows["auto"]["reduced_model_temperature_c"] - rows["low"]["reduced_model_temperature_c"]
    )
    assert full > 20.0 and full == pytest.approx(reduced, rel=0.15)
