"""Driveline: engine maps, torque through the ratios, shift logic, hold gear, retarder, and a
full-throttle point-mass run with a plausible top speed and 0-60 km/h time."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from truckgym.envs.vehicle import resistance as res
from truckgym.envs.vehicle.driveline import RPM, Driveline, DrivelineParams
from truckgym.envs.vehicle.endurance import ExhaustBrakeParams, RetarderParams

P = DrivelineParams.from_asset()
RET = RetarderParams.from_asset()
EXH = ExhaustBrakeParams.from_asset()
R = 0.536  # [m] rolling radius of the tire asset (the Driveline's default)
DT = 1.0 / 240.0  # [s] the vehicle's physics step


def omega_for(gear: int, rpm: float) -> float:
    """Wheel spin [rad/s] that puts the engine at ``rpm`` in ``gear``."""
    return rpm * RPM / (P.gear_ratios[gear - 1] * P.final_drive_ratio)


def test_asset_loads_with_units_and_sources():
    from truckgym.assets import load_toml

    doc = load_toml("vehicle/driveline.toml")
    assert set(doc["params"]) == {f.name for f in dataclasses.fields(DrivelineParams)}
    assert all(e["unit"] and e["source"] for e in doc["params"].values())
    assert P.n_gears == 12 and P.driven_wheels == 4
    assert Driveline().wheel_radius == R


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"gear_ratios": (14.93, 11.64, 12.0, *P.gear_ratios[3:])}, "gear_ratios must be > 0 and"),
        ({"gear_efficiencies": (0.96,) * 11}, "gear_efficiencies must have one value"),
        ({"upshift_speed": 1300.0}, "lands at"),  # hysteresis broken: would hunt
        ({"motoring_torque": (10.0, *P.motoring_torque[1:])}, "motoring_torque must be <= 0"),
        ({"full_load_torque": P.full_load_torque[:-1]}, "same length"),
        ({"idle_speed": 1000.0}, "idle_speed < launch_speed"),
        ({"final_drive_efficiency": 1.2}, "final_drive_efficiency"),
        ({"driven_wheels": 2.5}, "driven_wheels must be an integer"),
        ({"shift_time": -1.0}, "shift_time must be >= 0"),
        ({"shift_time": float("inf")}, "shift_time must be finite"),
    ],
)
def test_params_validation_names_the_field(change, message):
    with pytest.raises(ValueError, match=message):
        dataclasses.replace(P, **change)


def test_engine_maps_interpolate_the_table_and_throttle_blends():
    d = Driveline()
    for rpm, t_full, t_mot in zip(
        P.engine_speed_points, P.full_load_torque, P.motoring_torque, strict=True
    ):
        assert d.full_load_torque(rpm * RPM) == pytest.approx(t_full, rel=1e-12)
        assert d.motoring_torque(rpm * RPM) == pytest.approx(t_mot, rel=1e-12)
    w = 1500.0 * RPM  # midway between the 1400 and 1600 rpm points
    assert d.full_load_torque(w) == pytest.approx(0.5 * (1641.0 + 1483.0))
    for u in (0.0, 0.3, 1.0):
        expect = d.motoring_torque(w) + u * (d.full_load_torque(w) - d.motoring_torque(w))
        assert d.engine_torque(w, u) == pytest.approx(expect, rel=1e-12)
    # Rated point of the VECTO curve: 250 kW at 1800 rpm (within 1 %).
    assert d.full_load_torque(1800 * RPM) * 1800 * RPM == pytest.approx(250e3, rel=0.01)


@pytest.mark.parametrize("gear", [1, 4, 8, 12])
@pytest.mark.parametrize("throttle", [0.0, 0.4, 1.0])
def test_wheel_torque_is_engine_torque_times_ratios_and_efficiency(gear, throttle):
    d = Driveline()
    rpm = 1450.0  # inside the shift band: no shift
    w = omega_for(gear, rpm)
    d.reset(w * R, gear=gear)
    s = d.step(DT, throttle, 0.0, w, w * R)
    assert s.gear == gear and not s.shifting and not s.clutch_slipping
    t_e = d.engine_torque(rpm * RPM, throttle)
    ratio = P.gear_ratios[gear - 1] * P.final_drive_ratio
    eta = P.gear_efficiencies[gear - 1] * P.final_drive_efficiency
    # Losses take power out: multiply when driving, divide when the wheels drive the engine.
    expect = t_e * ratio * (eta if t_e >= 0 else 1.0 / eta) / 4
    assert s.wheel_torque == pytest.approx(expect, rel=1e-12)
    assert s.engine_speed == pytest.approx(rpm * RPM, rel=1e-12)
    assert s.engine_power == pytest.approx(t_e * rpm * RPM, rel=1e-12)
    assert (s.wheel_torque < 0) == (throttle == 0.0)
    # Reflected inertia J_e (i_g i_0)^2 / 4 + J_p i_0^2 / 4 while the clutch is closed.
    j = (P.engine_inertia * ratio**2 + P.prop_shaft_inertia * P.final_drive_ratio**2) / 4
    assert s.reflected_inertia == pytest.approx(j, rel=1e-12)
    assert d.reflected_inertia() == pytest.approx(j, rel=1e-12)


def test_reset_picks_a_gear_in_band():
    d = Driveline()
    d.reset(0.0)
    assert d.gear == 1
    for kmh in (10, 30, 50, 80):
        d.reset(kmh / 3.6)
        rpm = kmh / 3.6 / R * P.gear_ratios[d.gear - 1] * P.final_drive_ratio / RPM
        assert P.downshift_speed <= rpm, (kmh, d.gear, rpm)
        assert rpm <= P.upshift_speed or d.gear == 12, (kmh, d.gear, rpm)


def _shift_log(d, speeds, throttle=0.5, hold=False, retarder=0.0, dt=0.05):
    gears, times = [d.gear], []
    for k, v in enumerate(speeds):
        s = d.step(dt, throttle, retarder, v / R, v, hold)
        if s.gear != gears[-1]:
            times.append(k * dt)
        gears.append(s.gear)
    return np.array(gears), np.array(times)


def test_no_hunting_under_slowly_varying_speed():
    d = Driveline()
    # Ramp 1 -> 85 km/h over 10 min, then back down: gears move one way per ramp only.
    up = np.linspace(1.0, 85.0, 12000) / 3.6
    d.reset(up[0])
    gears, _ = _shift_log(d, up)
    assert np.all(np.diff(gears) >= 0) and gears[-1] == 12
    gears, _ = _shift_log(d, up[::-1])
    assert np.all(np.diff(gears) <= 0) and gears[-1] <= 2
    # Speed wobbling +-2 % around the 6->7 upshift point for 2 min: at most the one upshift.
    v0 = omega_for(6, P.upshift_speed) * R
    t = np.arange(0.0, 120.0, 0.05)
    wobble = v0 * (1.0 + 0.02 * np.sin(2 * np.pi * t / 10.0))
    d.reset(v0 * 0.97, gear=6)
    gears, times = _shift_log(d, wobble)
    assert len(times) <= 1 and set(gears) <= {6, 7}


def test_shift_interruption_dwell_and_reversal_delay():
    d = Driveline()
    v = omega_for(6, 1950.0) * R  # above the upshift speed in gear 6
    d.reset(v, gear=6)
    flags, torques = [], []
    for _ in range(int(3.0 / 0.01)):
        s = d.step(0.01, 1.0, 0.0, v / R, v)
        flags.append(s.shifting)
        torques.append(s.wheel_torque)
    flags = np.array(flags)
    assert d.gear == 7
    # Torque interrupted for shift_time (1.0 s) within one step, then restored.
    assert flags.sum() * 0.01 == pytest.approx(P.shift_time, abs=0.011)
    assert np.all(np.array(torques)[flags] == 0.0) and torques[-1] > 0
    # Now demand a downshift (gear-7 engine at 1000 rpm, below downshift, above idle): it
    # must wait for the reversal delay of 6 s after the upshift.
    v = omega_for(7, 1000.0) * R
    t_down = None
    for k in range(int(10.0 / 0.01)):
        s = d.step(0.01, 1.0, 0.0, v / R, v)
        if s.gear < 7:
            t_down = 3.0 + k * 0.01
            break
    assert t_down is not None
    assert P.reversal_delay - 0.02 <= t_down <= P.reversal_delay + 0.02
    # Shifts on a fast ramp are at least min_shift_interval apart.
    d.reset(0.5)
    _, times = _shift_log(d, np.linspace(0.5, 25.0, 1200), throttle=1.0)
    assert np.all(np.diff(times) >= P.min_shift_interval - 1e-9)


def test_hold_gear_keeps_a_low_gear_on_a_descent():
    # 40 -> 50 km/h downhill: the held gear (engine-brake window) never upshifts, while the
    # free gearbox coasts up into higher gears.
    speeds = np.linspace(40.0, 50.0, 1200) / 3.6
    free, held = Driveline(), Driveline()
    free.reset(speeds[0])
    held.reset(speeds[0])
    g_free, _ = _shift_log(free, speeds, throttle=0.0)
    g_held, _ = _shift_log(held, speeds, throttle=0.0, hold=True)
    assert np.all(np.diff(g_held) <= 0) and g_held[-1] < g_free[-1]
    # Speeding up to 75 km/h the held gear only climbs to protect the engine, and always
    # stays at or below the free gear.
    speeds = np.linspace(40.0, 75.0, 1800) / 3.6
    free.reset(speeds[0])
    held.reset(speeds[0])
    g_free, _ = _shift_log(free, speeds, throttle=0.0)
    g_held, _ = _shift_log(held, speeds, throttle=0.0, hold=True)
    assert np.all(g_held <= g_free) and g_free[-1] == 12
    # Retarder on with throttle 0 also counts as retarding demand.
    ret = Driveline()
    ret.reset(speeds[0])
    g_ret, _ = _shift_log(ret, speeds, throttle=0.0, retarder=0.5)
    np.testing.assert_array_equal(g_ret, g_held)
    # Hold mode in top gear at 40 km/h downshifts into the engine-brake window.
    d = Driveline()
    v = 40.0 / 3.6
    d.reset(v, gear=12)
    for _ in range(200):
        s = d.step(0.05, 0.0, 0.0, v / R, v, hold_gear=True)
    rpm = s.engine_speed / RPM
    assert P.engine_brake_min_speed <= rpm <= P.engine_brake_max_speed
    assert s.wheel_torque < 0.0
    # The steady helper picks the same gear (lowest with engine <= 2100 rpm).
    assert d.max_retarding_force(v)[1] == s.gear


def test_hold_gear_upshifts_only_above_the_overspeed_limit():
    d = Driveline()
    v_over = omega_for(9, P.overspeed_limit + 50.0) * R
    d.reset(v_over, gear=9)
    for _ in range(100):
        s = d.step(0.05, 0.0, 0.0, v_over / R, v_over, hold_gear=True)
    assert s.gear == 10 and s.engine_speed / RPM <= P.overspeed_limit


def _request_log(d, v, seconds, dt=0.05, **flags):
    """Gears (after every step) and shift start times [s] at a steady speed ``v`` [m/s]."""
    gears, times, last = [], [], d.gear
    for k in range(round(seconds / dt)):
        s = d.step(dt, 0.0, 0.0, v / R, v, **flags)
        if s.gear != last:
            times.append(k * dt)
        last = s.gear
        gears.append(s.gear)
    return np.array(gears), np.array(times)


def test_downshift_request_lowers_the_gear_by_exactly_one():
    # gear 11 at 1800 rpm: inside the engine-brake window, so hold_gear keeps it; the request
    # takes gear 10 (2250 rpm) at once, and gear 9 (2880 rpm) would overspeed: it stays
    v = omega_for(11, 1800.0) * R
    held, down = Driveline(), Driveline()
    held.reset(v, gear=11)
    down.reset(v, gear=11)
    g_held, _ = _request_log(held, v, 10.0, hold_gear=True)
    s = down.step(0.05, 0.0, 0.0, v / R, v, downshift=True)
    assert s.gear == 10 and s.shifting and s.wheel_torque == 0.0  # the clutch opens
    g_down, _ = _request_log(down, v, 10.0, downshift=True)
    assert np.all(g_held == 11) and np.all(g_down == 10)
    assert down.step(0.05, 0.0, 0.0, v / R, v, hold_gear=True).engine_speed / RPM == pytest.approx(
        1800.0 * P.gear_ratios[9] / P.gear_ratios[10]
    )
    # the request implies the hold-gear mode: with it no upshift below the overspeed limit
    # (the free schedule upshifts at 1900 rpm), with the schedule alone a 2250 rpm gear 10
    # goes back up
    free = Driveline()
    free.reset(v, gear=10)
    g_free, _ = _request_log(free, v, 10.0)
    assert g_free[-1] == 11


def test_downshift_request_refuses_a_gear_that_would_overspeed_the_engine():
    # gear 11 at 2050 rpm: gear 10 would turn the engine at 2560 rpm > the 2500 rpm limit
    rpm = 1.01 * P.overspeed_limit * P.gear_ratios[10] / P.gear_ratios[9]
    v = omega_for(11, rpm) * R
    d = Driveline()
    d.reset(v, gear=11)
    gears, times = _request_log(d, v, 10.0, downshift=True)
    assert np.all(gears == 11) and times.size == 0
    # just below the limit it is taken
    v = omega_for(11, 0.99 * rpm) * R
    d.reset(v, gear=11)
    gears, _ = _request_log(d, v, 1.0, downshift=True)
    assert gears[-1] == 10
    # and in first gear there is none lower
    v = omega_for(1, 1500.0) * R
    d.reset(v, gear=1)
    gears, _ = _request_log(d, v, 5.0, downshift=True)
    assert np.all(gears == 1)


def test_a_held_downshift_request_takes_one_gear_per_min_shift_interval():
    # a wide overspeed limit lets the engine take several gears: the held request walks down
    # one gear per min_shift_interval (2 s) and stops where the next gear would overspeed
    params = dataclasses.replace(P, overspeed_limit=4000.0)
    v = omega_for(11, 1700.0) * R
    d = Driveline(params)
    d.reset(v, gear=11)
    dt = 0.05
    gears, times = _request_log(d, v, 12.0, dt=dt, downshift=True)
    expected = [10, 9, 8]  # 8: 3500 rpm; 7 would be 4520 rpm
    assert sorted(set(gears), reverse=True) == expected
    assert np.all(np.diff(gears) >= -1)  # one gear at a time
    assert np.diff(times) == pytest.approx([params.min_shift_interval] * 2, abs=dt + 1e-9)
    # no shift while one is in progress: a shift_time longer than the step keeps the gear
    d.reset(v, gear=11)
    s = [d.step(dt, 0.0, 0.0, v / R, v, downshift=True) for _ in range(3)]
    assert [x.gear for x in s] == [10, 10, 10] and all(x.shifting for x in s)
    # after an upshift the request waits the reversal delay as every downshift does
    up = omega_for(10, 1950.0) * R
    d.reset(up, gear=10)
    while d.gear == 10:
        d.step(dt, 0.5, 0.0, up / R, up)  # the free schedule upshifts above 1900 rpm
    v = omega_for(11, 1700.0) * R
    gears, times = _request_log(d, v, 10.0, dt=dt, downshift=True)
    assert times[0] == pytest.approx(params.reversal_delay, abs=dt + 1e-9)


def test_engine_braking_and_retarder_are_negative_and_bounded():
    d = Driveline()
    i0, eta0 = P.final_drive_ratio, P.final_drive_efficiency
    bound = (
        max(-t for t in P.motoring_torque) * P.gear_ratios[0] * i0 / (0.96 * eta0)
        + RET.max_torque * i0 / eta0
    ) / 4
    for gear in range(1, 13):
        for rpm in (P.launch_speed + 1, 1200.0, 1800.0, 2400.0):
            for level in (0.0, 1.0):
                w = omega_for(gear, rpm)
                d.reset(w * R, gear=gear)
                for _ in range(50):  # let the retarder fill settle
                    s = d.step(0.05, 0.0, level, w, w * R, hold_gear=True)
                assert -bound <= s.wheel_torque < 0.0
                assert s.retarder_torque <= 0.0 and s.engine_torque <= 0.0


def test_retarder_characteristic():
    d = Driveline()
    t_max, p_max, knee = RET.max_torque, RET.max_power, RET.knee_speed
    # Quadratic below the knee, the torque plateau, then the power limit.
    assert d.retarder_shaft_torque(500 * RPM) == pytest.approx(t_max * 0.25, rel=1e-12)
    assert d.retarder_shaft_torque(knee * RPM) == pytest.approx(t_max, rel=1e-12)
    w = 2000 * RPM
    assert d.retarder_shaft_torque(w) == pytest.approx(p_max / w, rel=1e-12)
    assert d.retarder_shaft_torque(w, 0.5) == pytest.approx(0.5 * p_max / w, rel=1e-12)
    assert d.retarder_shaft_torque(0.0) == 0.0 and d.retarder_shaft_torque(-5.0) == 0.0
    curve = [d.retarder_shaft_torque(x * RPM) for x in np.linspace(1, 3000, 300)]
    assert max(curve) <= t_max
    assert max(c * x * RPM for c, x in zip(curve, np.linspace(1, 3000, 300), strict=True)) <= (
        p_max * (1 + 1e-12)
    )
    # In the step: torque at the wheels and absorbed power, after the fill lag.
    v = 60 / 3.6
    d.reset(v)
    s = d.step(RET.time_constant, 0.0, 1.0, v / R, v)
    fill = 1.0 - math.exp(-1.0)  # one time constant of the first-order fill
    w_p = v / R * P.final_drive_ratio
    t_sh = d.retarder_shaft_torque(w_p) * fill
    assert s.retarder_power == pytest.approx(t_sh * w_p, rel=1e-12)
    assert s.retarder_torque == pytest.approx(
        -t_sh * P.final_drive_ratio / P.final_drive_efficiency / 4, rel=1e-12
    )


def test_launch_clutch_slips_then_locks():
    d = Driveline()
    d.reset(0.0)
    s = d.step(DT, 0.0, 0.0, 0.0, 0.0)
    assert s.clutch_slipping and s.wheel_torque == 0.0  # no creep at zero throttle
    s = d.step(DT, 0.6, 0.0, 0.0, 0.0)
    assert s.clutch_slipping and s.wheel_torque > 0.0
    assert P.idle_speed * RPM <= s.engine_speed <= P.launch_speed * RPM
    assert s.reflected_inertia == pytest.approx(P.prop_shaft_inertia * P.final_drive_ratio**2 / 4)
    w = omega_for(1, P.launch_speed + 20)
    s = d.step(DT, 0.6, 0.0, w, w * R)
    assert not s.clutch_slipping and s.engine_speed == pytest.approx(w * 14.93 * 4.8)


def _full_throttle_run(t_end, dt=0.01):
    """Point mass on flat ground: m_eff dv/dt = 4 T_w / r - F_aero - f_r m g."""
    d = Driveline()
    m, j_w, g = 25000.0, 20.97, 9.80665
    v, t, t60, rpm = 0.0, 0.0, None, []
    d.reset(0.0)
    while t < t_end:
        s = d.step(dt, 1.0, 0.0, v / R, v)
        f = 4 * s.wheel_torque / R - res.aero_drag_force(v) - 0.015 * m * g
        m_eff = m + (6 * j_w + 4 * s.reflected_inertia) / R**2
        v = max(v + f / m_eff * dt, 0.0)
        t += dt
        rpm.append(s.engine_speed / RPM)
        if t60 is None and v >= 60 / 3.6:
            t60 = t
    return v, t60, np.array(rpm)


def test_full_throttle_top_speed_and_acceleration_are_plausible():
    v, t60, rpm = _full_throttle_run(300.0)
    # Top speed: a loaded Chinese 6x4 rigid truck is governed/geared to about 80-100 km/h
    # (China's expressway limit for trucks is 100 km/h); here the governor (2200 rpm) in
    # direct top gear with i_0 = 4.8 sets it.
    assert 80.0 <= v * 3.6 <= 100.0
    # 0-60 km/h: a hard lower bound is the kinetic energy at 250 kW with no losses,
    # 0.5 m v^2 / P = 13.9 s; 45 s is a generous upper bound for 100 kg/kW (state your
    # source: derived bounds, see docs/vehicle_driveline.md).
    assert 0.5 * 25000 * (60 / 3.6) ** 2 / 250e3 < t60 < 45.0
    assert rpm.min() >= P.idle_speed - 1e-9
    assert rpm.max() <= P.max_engine_speed + 1e-9


def test_bad_input_names_the_argument():
    d = Driveline()
    for kwargs, name in (
        ({"dt": 0.0}, "dt"),
        ({"throttle": 1.5}, "throttle"),
        ({"retarder": -0.1}, "retarder"),
        ({"wheel_omega": float("nan")}, "wheel_omega"),
        ({"vehicle_speed": float("inf")}, "vehicle_speed"),
    ):
        args = {
            "dt": DT,
            "throttle": 0.5,
            "retarder": 0.0,
            "wheel_omega": 10.0,
            "vehicle_speed": 5.0,
        } | kwargs
        with pytest.raises(ValueError, match=name):
            d.step(**args)
    with pytest.raises(ValueError, match="gear must be an integer in"):
        d.reset(10.0, gear=13)
    with pytest.raises(ValueError, match="vehicle_speed"):
        d.reset(-1.0)
    with pytest.raises(ValueError, match="throttle"):
        d.engine_torque(100.0, 2.0)


def test_deterministic():
    a = _full_throttle_run(40.0)
    b = _full_throttle_run(40.0)
    assert a[0] == b[0] and a[1] == b[1]
    np.testing.assert_array_equal(a[2], b[2])


# ------------------------------------------------------------------------- exhaust brake
def test_exhaust_brake_torque_is_the_pumping_work_against_its_back_pressure():
    """T = p_b V_d / (4 pi) for a four-stroke engine: 4.0 bar in 7.7 l at and above 1800 rpm,
    p_b ~ n^2 below (the derivation in exhaust_brake.toml), checked at the table's points."""
    full = 4.0e5 * 7.7e-3 / (4.0 * math.pi)  # [N m]
    for n in EXH.engine_speed_points:
        expect = full * min(1.0, (n / 1800.0) ** 2)
        assert EXH.engine_torque(n * RPM) == pytest.approx(expect, abs=0.05)  # table: 0.1 N m
    assert EXH.engine_torque(0.0) == EXH.torque[0]
    assert EXH.engine_torque(5000 * RPM) == EXH.torque[-1]


def _settled(d, gear, rpm, level, throttle=0.0):
    w = omega_for(gear, rpm)
    d.reset(w * R, gear=gear)
    for _ in range(100):  # 5 s: the valve lag (0.3 s) settled
        s = d.step(0.05, throttle, level, w, w * R, hold_gear=True)
    return s


def test_exhaust_brake_is_on_off_and_adds_to_the_motoring_drag():
    d = Driveline(endurance=EXH)
    bare = Driveline(endurance=None)
    gear, rpm = 8, 1900.0
    ratio = P.gear_ratios[gear - 1] * P.final_drive_ratio
    eta = 0.96 * P.final_drive_efficiency
    off = _settled(bare, gear, rpm, 1.0)
    for level in (0.0, 0.3, 0.5):  # at or below the 0.5 threshold: off
        s = _settled(d, gear, rpm, level)
        assert s.wheel_torque == pytest.approx(off.wheel_torque, rel=1e-12)
        assert s.retarder_power == 0.0
    for level in (0.51, 1.0):  # on: the table's torque at the flywheel, through the gearbox
        s = _settled(d, gear, rpm, level)
        t_x = EXH.engine_torque(s.engine_speed)
        # 1e-6: the valve is within exp(-5 s / 0.3 s) = 6e-8 of fully on after 5 s
        assert s.wheel_torque - off.wheel_torque == pytest.approx(-t_x * ratio / eta / 4, rel=1e-6)
        assert s.retarder_power == pytest.approx(t_x * s.engine_speed, rel=1e-6)
        assert s.retarder_torque == 0.0  # no prop-shaft retarder on this truck
    # the accelerator releases it; a vehicle without an endurance brake has none to give
    assert _settled(d, gear, rpm, 1.0, throttle=0.2).retarder_power == 0.0
    assert off.retarder_power == 0.0 and bare.retarder_shaft_torque(2000 * RPM) == 0.0


def test_exhaust_valve_follows_its_first_order_lag():
    d = Driveline(endurance=EXH)
    w = omega_for(8, 1900.0)
    d.reset(w * R, gear=8)
    s = d.step(EXH.time_constant, 0.0, 1.0, w, w * R, hold_gear=True)
    assert s.retarder_power == pytest.approx(
        (1.0 - math.exp(-1.0))
        * EXH.engine_torque(w * P.gear_ratios[7] * P.final_drive_ratio)
        * s.engine_speed,
        rel=1e-9,
    )


def test_max_retarding_force_counts_the_exhaust_brake_above_its_threshold():
    d = Driveline(endurance=EXH, wheel_radius=R)
    bare = Driveline(endurance=None, wheel_radius=R)
    v = 30 / 3.6
    f0, g0 = bare.max_retarding_force(v, 1.0)
    f_off, _ = d.max_retarding_force(v, 0.5)
    f_on, g = d.max_retarding_force(v, 1.0)
    assert f_off == pytest.approx(f0) and g == g0
    ratio = P.gear_ratios[g - 1] * P.final_drive_ratio
    w_e = v / R * ratio
    eta = P.gear_efficiencies[g - 1] * P.final_drive_efficiency
    assert f_on - f0 == pytest.approx(EXH.engine_torque(w_e) * ratio / eta / R, rel=1e-9)


def test_low_gear_retarding_force_is_the_lowest_gear_under_the_overspeed_limit():
    d = Driveline(endurance=EXH, wheel_radius=R)
    for kmh in (30.0, 45.0, 60.0, 75.0, 90.0):
        v = kmh / 3.6
        f_auto, g_auto = d.max_retarding_force(v, 1.0)
        f_low, g_low = d.max_retarding_force(v, 1.0, low_gear=True)
        rpm = [v / R * r * P.final_drive_ratio / RPM for r in P.gear_ratios]
        # closed form: the lowest gear at or below 2500 rpm, the next lower one above it
        assert rpm[g_low - 1] <= P.overspeed_limit
        assert g_low == 1 or rpm[g_low - 2] > P.overspeed_limit
        # never a higher gear nor less retarding than the engine-brake mode's 2100 rpm gear
        assert g_low <= g_auto and f_low >= f_auto
    # at 60 km/h the two differ by a gear (2100 rpm caps gear 11, 2500 rpm admits 10)
    assert d.max_retarding_force(60 / 3.6, 1.0, low_gear=True)[1] == (
        d.max_retarding_force(60 / 3.6, 1.0)[1] - 1
    )
    with pytest.raises(ValueError, match="low_gear"):
        d.max_retarding_force(20.0, 1.0, low_gear="yes")


def test_the_held_down_request_settles_in_the_low_gear_of_the_steady_helper():
    # the stepped driveline and max_retarding_force(low_gear=True) agree on the gear, from the
    # top gear at 60 and 75 km/h (one gear per 2 s shift interval)
    for kmh in (60.0, 75.0):
        v = kmh / 3.6
        d = Driveline(wheel_radius=R)
        d.reset(v, gear=12)
        gears, _ = _request_log(d, v, 30.0, downshift=True)
        assert gears[-1] == d.max_retarding_force(v, 0.0, low_gear=True)[1]
