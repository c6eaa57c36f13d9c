"""Brakes: pneumatic lag (ECE R13), torque capacity, fade, failure flag, drum thermal model
against its closed form, an ODE reference and the energy books, the GSRS comparison and the
safe-descent-speed function."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from truckgym.envs.vehicle import brakes as br
from truckgym.envs.vehicle import descent as ds
from truckgym.envs.vehicle.brakes import BrakeParams, BrakeSystem
from truckgym.envs.vehicle.descent import GsrsParams

P = BrakeParams.from_asset()
G = 9.80665  # [m/s^2]
R = 0.536  # [m] rolling radius
SIGMA = 5.670374419e-8  # [W/(m^2 K^4)]
F_TO_C = 5.0 / 9.0


def test_assets_load_with_units_and_sources():
    from truckgym.assets import load_toml

    doc = load_toml("vehicle/brakes.toml")
    # max_torque_trailer: a vehicle with a trailer sets it (the rigid truck's file has none)
    assert set(doc["params"]) == {f.name for f in dataclasses.fields(BrakeParams)} - {
        "max_torque_trailer"
    }
    assert set(doc["gsrs"]) == {f.name for f in dataclasses.fields(GsrsParams)}
    for table in ("params", "gsrs"):
        assert all(e["unit"] and e["source"] for e in doc[table].values())
    g = GsrsParams.from_asset()
    assert (g.ambient_temperature, g.initial_temperature, g.temperature_limit) == (90, 150, 500)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"drum_mass": 0.0}, "drum_mass must be > 0"),
        ({"fade_factors": (1.0, 0.9, 0.95, 0.3)}, "fade_factors must start at 1"),
        ({"fade_temperatures": (260.0, 250.0, 455.0, 675.0)}, "must be increasing"),
        ({"fade_factors": (1.0, 0.5)}, "equal length"),
        ({"emissivity": 1.5}, "emissivity"),
        ({"dead_time": -0.1}, "dead_time must be >= 0"),
        ({"specific_heat": float("nan")}, "specific_heat must be finite"),
    ],
)
def test_params_validation_names_the_field(change, message):
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(P, **change)


def _t75(dt: float) -> float:
    b = BrakeSystem()
    t = 0.0
    while b.pressure < 0.75 * P.max_pressure:
        b.torque_capacity(dt, 1.0, False)
        t += dt
    return t


def test_pneumatic_response_time_meets_ece_r13():
    # Continuous model: t75 = dead_time + tau ln 4; the discrete response hits 75 % within
    # one step of it, at 240 Hz and 100 Hz alike (exact exponential update).
    expect = P.dead_time + P.time_constant * math.log(4.0)
    for dt in (1 / 240, 1 / 100):
        assert expect <= _t75(dt) <= expect + dt + 1e-9
    # ECE R13 Annex 6: at most 0.6 s to 75 % of the asymptotic pressure.
    assert _t75(1 / 240) <= 0.6
    # Nothing reaches the chambers during the dead time.
    b = BrakeSystem()
    for _ in range(int(P.dead_time / 0.01) - 1):
        b.torque_capacity(0.01, 1.0, False)
    assert b.pressure == 0.0
    # Release follows the same lag back to zero.
    for _ in range(600):
        b.torque_capacity(0.01, 1.0, False)
    assert b.pressure == pytest.approx(P.max_pressure, rel=1e-6)
    for _ in range(600):
        b.torque_capacity(0.01, 0.0, False)
    assert b.pressure == pytest.approx(0.0, abs=1e-3)


def test_full_pedal_gives_the_design_deceleration_and_park_holds_18_percent():
    b = BrakeSystem()
    for _ in range(800):
        cap = b.torque_capacity(0.01, 1.0, False)
    np.testing.assert_allclose(cap, P.max_torque, rtol=1e-9)
    # 0.75 g at 25 t on a cold brake, split 7/9/9 t like the static axle loads.
    assert cap.sum() / R / (25000 * G) == pytest.approx(0.75, rel=2e-3)
    axle = cap.reshape(3, 2).sum(axis=1)
    np.testing.assert_allclose(axle / axle.sum(), [7 / 25, 9 / 25, 9 / 25], rtol=2e-3)
    # Parking brake: drive wheels only, holds the laden truck on 18 % (ECE R13).
    b.reset()
    park = b.torque_capacity(0.01, 0.0, True)
    assert np.all(park[:2] == 0.0) and np.all(park[2:] == P.park_torque)
    assert park.sum() / R > 25000 * G * math.sin(math.atan(0.18))
    # Anti-compounding: with both, a drive wheel gets the larger, not the sum.
    for _ in range(800):
        both = b.torque_capacity(0.01, 1.0, True)
    np.testing.assert_allclose(both, np.maximum(P.max_torque, br.DRIVEN * P.park_torque))


def test_fade_table_and_torque_reduction():
    temps = np.array(P.fade_temperatures)
    np.testing.assert_allclose(br.fade_factor(temps), P.fade_factors)
    assert br.fade_factor(20.0) == 1.0 and br.fade_factor(259.9) == 1.0
    fine = br.fade_factor(np.linspace(0, 900, 901))
    assert np.all(np.diff(fine) <= 0.0)
    # Half way between 315 C and 455 C: linear, (0.85 + 0.6) / 2.
    assert br.fade_factor(385.0) == pytest.approx(0.725, rel=1e-12)
    b = BrakeSystem()
    b.reset(temperature=[20, 20, 455, 455, 315, 700])
    for _ in range(800):
        cap = b.torque_capacity(0.01, 1.0, False)
    np.testing.assert_allclose(cap / P.max_torque, [1, 1, 0.6, 0.6, 0.85, 0.3], rtol=1e-9)
    np.testing.assert_allclose(b.fade_factor, [1, 1, 0.6, 0.6, 0.85, 0.3])


def test_failure_flag_switches_at_the_threshold_and_latches():
    b = BrakeSystem()
    t_fail = P.failure_temperature
    b.reset(temperature=[20, 20, 20, 20, 20, t_fail - 1.0])
    assert not b.failed
    # Enough heat to lift drum 6 by about 2 K in 0.01 s.
    power = np.zeros(6)
    power[5] = 2.0 * P.heat_capacity / 0.01
    b.absorb(0.01, power, 10.0)
    assert b.temperature[5] > t_fail and b.failed
    for _ in range(2000):  # cools back below the threshold: still failed
        b.absorb(0.5, np.zeros(6), 20.0)
    assert b.temperature[5] < t_fail and b.failed
    b.reset()
    assert not b.failed
    b.reset(temperature=t_fail + 1.0)
    assert b.failed


def test_thermal_model_matches_its_closed_form():
    # Without radiation: exponential approach to T_inf = T_amb + P / (h A) with
    # tau = m c / (h A). The integrator is exact for constant P and v: 1e-9 K.
    p = dataclasses.replace(P, emissivity=0.0)
    v, power = 15.0, 8000.0
    h_a = br.convection_coefficient(v, p) * p.cooling_area
    tau, t_inf = p.heat_capacity / h_a, p.ambient_temperature + power / h_a
    for dt, t_end in ((1 / 240, 60.0), (0.5, 1800.0)):
        b = BrakeSystem(p)
        b.reset(80.0)
        n = round(t_end / dt)
        for _ in range(n):
            b.absorb(dt, np.full(6, power), v)
        expect = t_inf + (80.0 - t_inf) * math.exp(-n * dt / tau)
        np.testing.assert_allclose(b.temperature, expect, rtol=0, atol=1e-9)
    # h(v): the still-air value at rest, h_ref at the reference speed.
    assert br.convection_coefficient(0.0, p) == p.convection_still
    assert br.convection_coefficient(p.reference_speed, p) == pytest.approx(
        p.convection_still + p.convection_ref
    )


def test_thermal_model_with_radiation_matches_an_ode_reference():
    # Independent reference: scipy's adaptive RK45 on the same ODE (rtol 1e-10). The
    # integrator's radiation is explicit per step: 0.2 K at 20 Hz over 20 min is ample.
    v, power, t_end = 8.0, 20000.0, 1200.0
    h_a = br.convection_coefficient(v) * P.cooling_area
    ta_k = P.ambient_temperature + 273.15

    def rhs(_t, y):
        rad = P.emissivity * SIGMA * P.cooling_area * ((y[0] + 273.15) ** 4 - ta_k**4)
        return [(power - h_a * (y[0] - P.ambient_temperature) - rad) / P.heat_capacity]

    ref = solve_ivp(rhs, (0, t_end), [40.0], rtol=1e-10, atol=1e-10).y[0, -1]
    b = BrakeSystem()
    b.reset(40.0)
    for _ in range(round(t_end / 0.05)):
        b.absorb(0.05, np.full(6, power), v)
    assert ref > 400.0  # hot enough for radiation to matter
    np.testing.assert_allclose(b.temperature, ref, atol=0.2)


def test_energy_books_close():
    # Stored heat = input - convected - radiated, over a random power/speed history.
    rng = np.random.default_rng(7)
    b = BrakeSystem()
    b.reset(35.0)
    for _ in range(5000):
        b.absorb(1 / 100, rng.uniform(0, 60e3, 6), rng.uniform(0, 25))
    balance = b.heat_input - b.heat_convected - b.heat_radiated
    np.testing.assert_allclose(b.stored_heat, balance, rtol=1e-9)
    assert np.all(b.heat_radiated > 0) and np.all(b.heat_convected > 0)


def _gsrs_lumped(v: float) -> BrakeParams:
    """A one-brake stand-in with GSRS's implied lumped constants at speed v [m/s]."""
    g = GsrsParams.from_asset()
    v_mph = v / 0.44704
    h_a = (g.k2_intercept + g.k2_slope * v_mph) * 745.69987 / F_TO_C  # [W/K]
    k1 = (g.k1_intercept + g.k1_slope * v_mph) / 3600.0  # [1/s]
    return dataclasses.replace(
        P,
        drum_mass=h_a / k1 / P.specific_heat,
        cooling_area=1.0,
        convection_still=h_a,
        convection_ref=0.0,
        emissivity=0.0,
        ambient_temperature=(g.ambient_temperature - 32) * F_TO_C,
    )


def test_gsrs_formula_and_our_integrator_agree_with_gsrs_constants():
    # GSRS is itself a lumped first-order model. Give each of our six drums 1/6 of GSRS's
    # implied heat capacity and h A (no radiation): the model is then linear and the mean
    # drum temperature must equal GSRS's closed form (two independent codes; 1e-6 K).
    for kmh in (30.0, 48.3, 70.0):
        v = kmh / 3.6
        t_gsrs = ds.gsrs_bottom_temperature(0.06, 5000.0, v, 25000.0)
        lump = _gsrs_lumped(v)
        p6 = dataclasses.replace(
            lump, drum_mass=lump.drum_mass / 6, convection_still=lump.convection_still / 6
        )
        t_ours = ds.descent_temperatures(
            0.06,
            5000.0,
            v,
            25000.0,
            retarding_force=73 * 745.69987 / v,
            initial_temperature=(150 - 32) * F_TO_C,
            brakes=p6,
            steps=50,
        )
        assert t_ours.mean() == pytest.approx(t_gsrs, abs=1e-6)


def test_gsrs_comparison_physical_parameters():
    """25 t, 6 %, 5 km at 30 mph with the same brake power (our road loads, GSRS's 73 hp
    engine brake), drums starting at Ti = 150 F in T0 = 90 F air.

    Documented result (docs/vehicle_driveline.md): GSRS 91.5 C; ours 289 C on the hottest
    (drive-axle) drum. Our drums heat about 8x more than GSRS says: GSRS's fitted constants
    imply a brake heat capacity of ~0.87 MJ/K for the whole truck (about 1.9 t of cast iron),
    ours is 6 drums x 45 kg = 0.124 MJ/K. We do not tune to GSRS; the bands below pin the
    documented numbers (+-5 %) and the explanation.
    """
    v = 30 * 0.44704
    t_gsrs = ds.gsrs_bottom_temperature(0.06, 5000.0, v, 25000.0)
    t_ours = ds.descent_temperatures(
        0.06,
        5000.0,
        v,
        25000.0,
        retarding_force=73 * 745.69987 / v,
        initial_temperature=(150 - 32) * F_TO_C,
        ambient_temperature=(90 - 32) * F_TO_C,
    )
    assert t_gsrs == pytest.approx(91.5, rel=0.05)
    assert t_ours.max() == pytest.approx(288.7, rel=0.05)
    c_gsrs = _gsrs_lumped(v).heat_capacity
    assert 6.0 < c_gsrs / (6 * P.heat_capacity) < 8.0


def test_descent_temperatures_match_stepping_the_brake_system():
    v, d, m, length = 12.0, 0.06, 25000.0, 4000.0
    t_vec = ds.descent_temperatures(
        d, length, v, m, retarding_force=4000.0, initial_temperature=50.0, steps=2000
    )
    from truckgym.envs.vehicle.resistance import steady_descent_brake_power

    power = steady_descent_brake_power(v, d, m, 4000.0) * P.max_torque / P.max_torque.sum()
    b = BrakeSystem()
    b.reset(50.0)
    dt = 0.05
    for _ in range(round(length / v / dt)):
        b.absorb(dt, power, v)
    np.testing.assert_allclose(b.temperature, t_vec, atol=0.05)


def test_safe_descent_speed_definition_and_trends():
    m, length = 25000.0, 5000.0
    limit = 260.0
    v6 = ds.safe_descent_speed(0.06, length, m)
    t_at = ds.descent_temperatures(
        0.06,
        length,
        v6,
        m,
        initial_temperature=(150 - 32) * F_TO_C,
        ambient_temperature=(90 - 32) * F_TO_C,
    ).max()
    t_above = ds.descent_temperatures(
        0.06,
        length,
        v6 + 0.01,
        m,
        initial_temperature=(150 - 32) * F_TO_C,
        ambient_temperature=(90 - 32) * F_TO_C,
    ).max()
    assert t_at <= limit < t_above
    speeds = [ds.safe_descent_speed(g, length, m) for g in (0.05, 0.06, 0.07, 0.08, 0.09, 0.10)]
    assert all(b <= a for a, b in itertools.pairwise(speeds))
    assert ds.safe_descent_speed(0.06, length, 30000.0) < v6
    assert ds.safe_descent_speed(0.06, 2 * length, m) < v6
    # Gentle grade: no limit in range. Retarder: faster. GSRS's rule: at least as fast.
    assert ds.safe_descent_speed(0.03, length, m) == pytest.approx(100 / 3.6)
    assert ds.safe_descent_speed(0.08, length, m, retarder=1.0) > ds.safe_descent_speed(
        0.08, length, m
    )
    assert ds.safe_descent_speed(0.05, length, m, conservative=False) >= speeds[0]
    # GSRS (transcribed constants) sets no limit for this truck on 6 % / 5 km.
    assert ds.gsrs_safe_descent_speed(0.06, length, m) == pytest.approx(100 / 3.6)
    assert ds.gsrs_safe_descent_speed(0.10, 20000.0, 36300.0) < 25 / 3.6


def test_bad_input_names_the_argument():
    b = BrakeSystem()
    with pytest.raises(ValueError, match="pedal"):
        b.torque_capacity(0.01, 1.2, False)
    with pytest.raises(ValueError, match="dt"):
        b.torque_capacity(0.0, 0.5, False)
    with pytest.raises(ValueError, match="friction_power must be >= 0"):
        b.absorb(0.01, [-1.0, 0, 0, 0, 0, 0], 10.0)
    with pytest.raises(ValueError, match="friction_power must have shape"):
        b.absorb(0.01, [1.0, 2.0], 10.0)
    with pytest.raises(ValueError, match="vehicle_speed"):
        b.absorb(0.01, np.zeros(6), float("nan"))
    with pytest.raises(ValueError, match="temperature"):
        b.reset(temperature=[20.0] * 5)
    with pytest.raises(ValueError, match="downgrade"):
        ds.safe_descent_speed(0.2, 5000.0, 25000.0)
    with pytest.raises(ValueError, match="length"):
        ds.gsrs_bottom_temperature(0.06, 0.0, 10.0, 25000.0)


def test_deterministic():
    def run():
        b = BrakeSystem()
        out = []
        for k in range(500):
            cap = b.torque_capacity(0.01, 0.5 + 0.5 * math.sin(k / 50), k > 400)
            b.absorb(0.01, cap * 2.0, 10.0)
            out.append(b.temperature)
        return np.array(out)

    np.testing.assert_array_equal(run(), run())


def test_compiled_thermal_update_equals_thermal_step():
    """``BrakeSystem.absorb`` runs a compiled loop; ``thermal_step`` is its numpy reference."""
    b = br.BrakeSystem()
    b.reset(np.array([20.0, 80.0, 150.0, 300.0, 420.0, 600.0]))
    t0 = b.temperature
    power = np.array([0.0, 1e3, 5e3, 2e4, 5e4, 1e5])  # [W]
    ref_t, ref_conv, ref_rad = br.thermal_step(t0, power, 12.5, 0.1, b.params)
    b.absorb(0.1, power, 12.5)
    np.testing.assert_allclose(b.temperature, ref_t, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(b.heat_convected, ref_conv, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(b.heat_radiated, ref_rad, rtol=1e-12, atol=1e-9)


def test_low_gear_descent_temperatures_use_the_low_gear_retarding_force():
    from truckgym.envs.vehicle.config import VehicleConfig

    cfg = VehicleConfig.coerce("rigid_6x4_exhaust", 1.0)
    line = ds.vehicle_driveline(cfg)
    v = 60 / 3.6
    t_low = ds.vehicle_descent_temperatures(cfg, 0.07, 4000.0, v, low_gear=True, steps=50)
    # the same as handing descent_temperatures the low gear's force at lever 1
    f_low = line.max_retarding_force(v, 1.0, low_gear=True)[0]
    t_given = ds.descent_temperatures(
        0.07,
        4000.0,
        v,
        cfg.gross_mass,
        retarding_force=f_low,
        initial_temperature=cfg.brakes.ambient_temperature,
        brakes=cfg.brakes,
        road=cfg.road_loads,
        steps=50,
        brake_torques=cfg.brake_torques,
    )
    np.testing.assert_allclose(t_low, t_given, rtol=1e-12)
    # more engine braking, cooler drums
    assert t_low.max() < ds.vehicle_descent_temperatures(cfg, 0.07, 4000.0, v, steps=50).max()
    with pytest.raises(ValueError, match="low_gear"):
        ds.descent_temperatures(0.07, 4000.0, v, 25000.0, retarding_force=1.0, low_gear=True)


def test_low_gear_safe_descent_speed_is_the_limit_of_the_low_gear_temperatures():
    from truckgym.envs.vehicle.config import VehicleConfig

    cfg = VehicleConfig.coerce("rigid_6x4_exhaust", 1.0)
    kw = {
        "driveline": ds.vehicle_driveline(cfg),
        "brakes": cfg.brakes,
        "road": cfg.road_loads,
        "brake_torques": cfg.brake_torques,
        "retarder": 1.0,
    }
    length = 300.0 / 0.07  # [m] 300 m of drop at 7 %
    v_auto = ds.safe_descent_speed(0.07, length, cfg.gross_mass, **kw)
    v_low = ds.safe_descent_speed(0.07, length, cfg.gross_mass, low_gear=True, **kw)
    assert v_low > v_auto + 5.0 / 3.6  # a gear lower buys more than 5 km/h here

    def hottest(v):
        return ds.descent_temperatures(
            0.07,
            length,
            v,
            cfg.gross_mass,
            initial_temperature=(150 - 32) * F_TO_C,  # GSRS's Ti, safe_descent_speed's default
            ambient_temperature=(90 - 32) * F_TO_C,
            low_gear=True,
            **kw,
        ).max()

    assert hottest(v_low) <= 260.0 < hottest(v_low + 0.01)
