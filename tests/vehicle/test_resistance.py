"""Road loads: drag formula, grade/rolling forces, closed-form coast-down, descent brake power."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from truckgym.envs.vehicle import resistance as res
from truckgym.envs.vehicle.resistance import RoadLoadParams

G = 9.80665  # [m/s^2] standard gravity, written out as the independent oracle


def test_asset_loads_with_units_and_sources():
    from truckgym.assets import load_toml

    doc = load_toml("vehicle/resistance.toml")
    # every field but g, whose one home is the package's standard gravity
    assert set(doc["params"]) == {f.name for f in dataclasses.fields(RoadLoadParams)} - {"gravity"}
    assert all(e["unit"] and e["source"] for e in doc["params"].values())
    p = RoadLoadParams.from_asset()
    assert p.gravity == G == 9.80665
    # The VECTO Class 9 rigid truck CdA that the split was chosen to match.
    assert p.drag_area == pytest.approx(5.2, rel=1e-12)


def test_aero_drag_matches_the_formula_and_signs():
    p = RoadLoadParams(drag_coefficient=0.6, frontal_area=9.0, air_density=1.2, gravity=G)
    # 0.5 * 1.2 * 5.4 * 20^2 = 1296 N (hand value)
    assert res.aero_drag_force(20.0, p) == pytest.approx(1296.0, rel=1e-12)
    assert res.aero_drag_force(20.0, p, headwind=5.0) == pytest.approx(0.5 * 1.2 * 5.4 * 625)
    # A tailwind faster than the truck pushes it (negative resisting force).
    assert res.aero_drag_force(5.0, p, headwind=-10.0) == pytest.approx(-0.5 * 1.2 * 5.4 * 25)
    arr = res.aero_drag_force(np.array([0.0, 10.0, 20.0]), p)
    np.testing.assert_allclose(arr, [0.0, 324.0, 1296.0])


def test_coast_down_is_the_closed_form():
    m, v, f_r = 25000.0, 15.0, 0.015
    p = res.road_load_params()
    for grade in (-0.08, -0.03, 0.0, 0.05):
        th = math.atan(grade)
        expect = -G * (math.sin(th) + f_r * math.cos(th)) - 0.5 * 1.225 * 5.2 * v * v / m
        got = res.coast_down_acceleration(v, grade, m, rolling_resistance=f_r, params=p)
        assert got == pytest.approx(expect, rel=1e-12, abs=1e-15)
    # Default rolling resistance is the tire asset's (the wheel integrator's), 0.015.
    assert res.default_rolling_resistance() == 0.015
    assert res.coast_down_acceleration(v, -0.06, m) == pytest.approx(
        res.coast_down_acceleration(v, -0.06, m, rolling_resistance=0.015)
    )
    # Steep enough: the coasting truck accelerates downhill; flat: it decelerates.
    assert res.coast_down_acceleration(10.0, -0.06, m) > 0.3
    assert res.coast_down_acceleration(10.0, 0.0, m) < 0.0


def test_steady_descent_brake_power():
    m, v, d = 25000.0, 13.4, 0.06
    th = math.atan(d)
    f = m * G * (math.sin(th) - 0.015 * math.cos(th)) - 0.5 * 1.225 * 5.2 * v * v  # [N]
    assert res.steady_descent_brake_power(v, d, m) == pytest.approx(f * v, rel=1e-12)
    assert res.steady_descent_brake_power(v, d, m, retarding_force=3000.0) == pytest.approx(
        (f - 3000.0) * v, rel=1e-12
    )
    # Gentle grade: rolling resistance alone holds the truck, brakes absorb nothing.
    assert res.steady_descent_brake_power(v, 0.01, m) == 0.0


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: res.aero_drag_force(float("nan")), "speed"),
        (lambda: res.grade_force(0.2, 25000.0), "grade must be in"),
        (lambda: res.grade_force(0.05, -1.0), "mass must be > 0"),
        (
            lambda: res.coast_down_acceleration(10.0, 0.0, 1e4, rolling_resistance=0.3),
            "rolling_resistance",
        ),
        (lambda: res.steady_descent_brake_power(10.0, -0.05, 25000.0), "downgrade"),
        (
            lambda: res.steady_descent_brake_power(10.0, 0.05, 25000.0, retarding_force=-1.0),
            "retarding_force",
        ),
    ],
)
def test_bad_input_names_the_argument(call, message):
    with pytest.raises(ValueError, match=message):
        call()


def test_params_validation_names_the_field():
    p = res.road_load_params()
    with pytest.raises(ValueError, match=r"RoadLoadParams\.frontal_area"):
        dataclasses.replace(p, frontal_area=0.0)
    with pytest.raises(ValueError, match="air_density must be finite"):
        dataclasses.replace(p, air_density=float("nan"))
