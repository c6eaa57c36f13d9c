"""Safety metrics: load transfer, kinematics, tire-force and brake statistics, accumulator."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from truckgym.envs.metrics import safety
from truckgym.envs.vehicle.params import G


def test_ltr_closed_forms_and_sign():
    assert safety.load_transfer_ratio(3.0, 1.0) == pytest.approx(-0.5)
    assert safety.load_transfer_ratio(1.0, 3.0) == pytest.approx(0.5)
    assert safety.load_transfer_ratio(0.0, 5.0) == 1.0  # left wheel lifted
    assert safety.load_transfer_ratio(5.0, 0.0) == -1.0
    assert safety.load_transfer_ratio(0.0, 0.0) == 0.0  # airborne axle: no transfer, not NaN
    with pytest.raises(ValueError, match="fz_left must be >= 0"):
        safety.load_transfer_ratio(-1.0, 2.0)
    with pytest.raises(ValueError, match="fz_right must be finite"):
        safety.load_transfer_ratio(1.0, np.nan)


def test_steady_left_turn_rigid_truck_ltr_matches_quasi_static_closed_form():
    # Rigid 3-axle truck, static axle loads W_i, CG height h, track t, steady left turn with
    # lateral acceleration a_y: each axle moves dF = W_i a_y h / (g t) to the right wheels, so
    # LTR_axle = LTR_vehicle = 2 a_y h / (g t) (> 0, right side loaded, as ISO 8855 implies).
    w_axle = np.array([65e3, 90e3, 90e3])  # [N]
    h, t = 1.6, 1.84  # [m]
    for ay in (0.5, 1.5, 3.0):  # [m/s^2]
        d = w_axle * ay * h / (G * t)
        fz = np.empty(6)
        fz[0::2], fz[1::2] = w_axle / 2 - d, w_axle / 2 + d
        expected = 2 * ay * h / (G * t)
        np.testing.assert_allclose(safety.axle_load_transfer(fz), expected, rtol=1e-12)
        assert safety.vehicle_load_transfer(fz) == pytest.approx(expected, rel=1e-12)
    # rollover threshold: LTR = 1 at a_y = g t / (2 h)
    ay_roll = G * t / (2 * h)
    d = w_axle * ay_roll * h / (G * t)
    fz = np.empty(6)
    fz[0::2], fz[1::2] = w_axle / 2 - d, w_axle / 2 + d
    assert safety.vehicle_load_transfer(np.clip(fz, 0, None)) == pytest.approx(1.0)


def test_ltr_batch_shapes_and_wheel_order():
    fz = np.array([[10.0, 30.0, 20.0, 20.0, 0.0, 40.0], [0.0, 0.0, 5.0, 15.0, 10.0, 10.0]])
    np.testing.assert_allclose(safety.axle_load_transfer(fz), [[0.5, 0.0, 1.0], [0.0, 0.5, 0.0]])
    np.testing.assert_allclose(safety.vehicle_load_transfer(fz), [60 / 120, 10 / 40])
    with pytest.raises(ValueError, match="fz must have an even number"):
        safety.axle_load_transfer(np.ones(5))
    assert len(safety.WHEELS) == 6 and safety.WHEELS[1] == "front_right"


def test_kinematics():
    assert safety.sideslip_angle(20.0, 1.0) == pytest.approx(math.atan(1.0 / 20.0))
    assert safety.slip_angle(10.0, -10.0) == pytest.approx(-math.pi / 4)
    assert safety.slip_angle(0.0, 0.0) == 0.0
    # steady circle: R = 100 m at 15 m/s: r = v/R, a_y = v^2/R
    v, radius = 15.0, 100.0
    assert safety.lateral_acceleration(v, v / radius) == pytest.approx(v**2 / radius)
    assert safety.lateral_acceleration(v, 0.0, vy_dot=0.3) == pytest.approx(0.3)
    # lane centre through the origin heading 30 deg: a point 2 m to its left
    h = math.radians(30.0)
    px, py = 5 * math.cos(h) - 2 * math.sin(h), 5 * math.sin(h) + 2 * math.cos(h)
    assert safety.lateral_offset(px, py, 0.0, 0.0, h) == pytest.approx(2.0)
    assert safety.lateral_offset(0.0, -1.0, 0.0, 0.0, 0.0) == pytest.approx(-1.0)


def test_longitudinal_slip_limits():
    slip = safety.longitudinal_slip(
        [20.0, 20.0, 20.0, 0.0, 0.0, 10.0], [20.0, 0.0, 22.0, 3.0, 0.0, 9.0]
    )
    np.testing.assert_allclose(slip, [0.0, -1.0, 2.0 / 22.0, 1.0, 0.0, -0.1])
    rng = np.random.default_rng(2)
    s = safety.longitudinal_slip(rng.uniform(0, 30, 1000), rng.uniform(0, 30, 1000))
    assert np.all(np.abs(s) <= 1.0) and np.all(np.isfinite(s))
    assert safety.longitudinal_slip(20.0, -5.0) == pytest.approx(-1.25)  # spun backwards
    with pytest.raises(ValueError, match="omega_r must be finite"):
        safety.longitudinal_slip(1.0, np.nan)


def test_tire_force_statistics_closed_form():
    fs = 200.0
    t = np.arange(int(10 * fs)) / fs
    amp = np.array([1e3, 2e3, 3e3, 4e3, 5e3, 6e3])
    fx = np.sin(2 * np.pi * 2.0 * t)[:, None] * amp  # whole periods
    fz = 4e4 + 0 * fx
    st = safety.tire_force_statistics(fx, -fx, fz, 0.01 * fx)
    np.testing.assert_allclose(st.rms_fx, amp / math.sqrt(2), rtol=1e-12)
    np.testing.assert_allclose(st.rms_fy, amp / math.sqrt(2), rtol=1e-12)
    np.testing.assert_allclose(st.peak_fx, amp, rtol=1e-12)
    np.testing.assert_allclose(st.rms_fz, 4e4, rtol=1e-12)
    np.testing.assert_allclose(st.rms_mz, 0.01 * amp / math.sqrt(2), rtol=1e-12)
    np.testing.assert_allclose(st.min_fz, 4e4)
    with pytest.raises(ValueError, match="same shape"):
        safety.tire_force_statistics(fx, fx[:-1], fz, fx)


def _run(rng, n, nw=6):
    return {
        "fx": rng.normal(0, 2e3, (n, nw)),
        "fy": rng.normal(0, 1e3, (n, nw)),
        "fz": np.where(rng.uniform(size=(n, nw)) < 0.01, 0.0, rng.uniform(5e3, 6e4, (n, nw))),
        "mz": rng.normal(0, 80, (n, nw)),
        "slip": rng.uniform(-0.2, 0.2, (n, nw)),
        "slip_angle": rng.normal(0, 0.03, (n, nw)),
        "roll": rng.normal(0, 0.02, n),
        "sideslip": rng.normal(0, 0.01, n),
        "lateral_acceleration": rng.normal(0, 1.0, n),
        "yaw_rate": rng.normal(0, 0.1, n),
        "lateral_offset": rng.normal(0, 0.3, n),
        "brake_temperature": np.cumsum(rng.uniform(0, 0.2, (n, nw)), axis=0) + 150.0,
    }


def test_summary_matches_independent_numpy_formulas():
    rng = np.random.default_rng(8)
    n, dt = 3000, 1 / 240
    run = _run(rng, n)
    s = safety.summarize(dt, **run)
    fz = run["fz"]
    left, right = fz[:, 0::2], fz[:, 1::2]
    tot = left + right
    ltr = np.where(tot > 0, (right - left) / np.where(tot > 0, tot, 1), 0)
    np.testing.assert_allclose(s.max_abs_ltr_axle, np.abs(ltr).max(axis=0), rtol=1e-12)
    vl, vr = left.sum(1), right.sum(1)
    assert s.max_abs_ltr_vehicle == pytest.approx(np.max(np.abs((vr - vl) / (vr + vl))))
    assert s.time_wheel_lift == pytest.approx(np.count_nonzero((fz == 0).any(1)) * dt)
    assert s.max_abs_roll == np.max(np.abs(run["roll"]))
    assert s.rms_lateral_acceleration == pytest.approx(
        np.sqrt(np.mean(run["lateral_acceleration"] ** 2)), rel=1e-12
    )
    np.testing.assert_allclose(s.max_abs_slip, np.abs(run["slip"]).max(0))
    np.testing.assert_allclose(s.tires.rms_fy, np.sqrt(np.mean(run["fy"] ** 2, 0)), rtol=1e-12)
    independent = safety.tire_force_statistics(run["fx"], run["fy"], fz, run["mz"])
    for f in dataclasses.fields(independent):
        np.testing.assert_allclose(
            getattr(s.tires, f.name), getattr(independent, f.name), rtol=1e-12, err_msg=f.name
        )
    bt = run["brake_temperature"]
    limit = safety.safety_params().brake_temperature_limit
    assert limit == 260.0
    np.testing.assert_allclose(s.brakes.max, bt.max(0))
    np.testing.assert_allclose(s.brakes.mean, bt.mean(0), rtol=1e-12)
    np.testing.assert_allclose(s.brakes.final, bt[-1])
    np.testing.assert_allclose(s.brakes.time_above_limit, (bt > limit).sum(0) * dt)
    assert s.brakes.time_any_above_limit == pytest.approx((bt > limit).any(1).sum() * dt)
    assert s.duration == pytest.approx(n * dt)


def test_brake_time_above_limit_on_a_ramp():
    # linear heating 200 -> 300 degC over 10 s: above 260 degC for the last 4 s
    dt = 0.01
    n = 1001
    temp = np.linspace(200.0, 300.0, n)[:, None] * np.ones(6)
    run = _run(np.random.default_rng(0), n)
    run["brake_temperature"] = temp
    s = safety.summarize(dt, **run)
    assert s.brakes.time_any_above_limit == pytest.approx(4.0, abs=dt)
    s2 = safety.summarize(dt, **run, brake_temperature_limit=290.0)
    assert s2.brakes.time_above_limit[0] == pytest.approx(1.0, abs=dt)


def test_accumulator_per_step_equals_summary():
    rng = np.random.default_rng(21)
    n, dt = 1500, 1 / 100
    run = _run(rng, n)
    ref = safety.summarize(dt, **run)
    acc = safety.SafetyAccumulator(dt)
    k = 0
    while k < n:  # mix single steps and chunks
        if (k // 100) % 2:
            acc.update(**{key: v[k] for key, v in run.items()})
            k += 1
        else:
            m = min(n, k + 37)
            acc.update_chunk(**{key: v[k:m] for key, v in run.items()})
            k = m
    got = acc.summary()
    a, b = dataclasses.asdict(got), dataclasses.asdict(ref)

    def close(x, y, path):
        if isinstance(x, dict):
            for kk in x:
                close(x[kk], y[kk], f"{path}.{kk}")
        elif x is None or y is None:  # a channel not tracked
            assert x is y, path
        else:
            np.testing.assert_allclose(x, y, rtol=1e-9, atol=0, err_msg=path)

    close(a, b, "summary")


def test_accumulator_empty_optional_channels_and_errors():
    acc = safety.SafetyAccumulator(0.01, track_lateral_offset=False, n_brakes=0)
    s = acc.summary()
    assert s.n_samples == 0 and s.max_abs_ltr_vehicle == 0.0 and s.brakes is None
    assert s.max_abs_lateral_offset is None and s.tires.rms_fx == (0.0,) * 6
    one = {key: v[0] for key, v in _run(np.random.default_rng(1), 1).items()}
    with pytest.raises(ValueError, match="lateral_offset must be given"):
        acc.update(**one)
    del one["lateral_offset"], one["brake_temperature"]
    acc.update(**one)
    assert acc.summary().n_samples == 1
    bad = dict(one, fx=np.array([1.0, np.nan, 0, 0, 0, 0]))
    with pytest.raises(ValueError, match="fx must be finite"):
        acc.update(**bad)
    with pytest.raises(ValueError, match="fz must be >= 0"):
        acc.update(**dict(one, fz=-np.ones(6)))
    with pytest.raises(ValueError, match="yaw_rate must be finite"):
        acc.update(**dict(one, yaw_rate=math.inf))
    with pytest.raises(ValueError, match="must each hold 6 numbers"):
        acc.update(**dict(one, fy=np.ones(4)))
    assert acc.summary().n_samples == 1  # rejected samples leave no trace
    full = safety.SafetyAccumulator(0.01)
    with pytest.raises(ValueError, match="brake_temperature must hold 6 values"):
        full.update(**dict(one, lateral_offset=0.0, brake_temperature=np.ones(3)))
    assert full.summary().n_samples == 0
    with pytest.raises(ValueError, match="dt must be in"):
        safety.SafetyAccumulator(0.0)
    with pytest.raises(ValueError, match="n_wheels must be an even integer"):
        safety.SafetyAccumulator(0.01, n_wheels=3)


def test_body_and_slip_angle_rms_and_the_wheel_roll_channel():
    rng = np.random.default_rng(5)
    n, dt = 800, 1 / 240
    run = _run(rng, n)
    wroll = rng.normal(0, 0.01, (n, 6))
    s = safety.summarize(dt, **run, wheel_roll=wroll)
    assert s.rms_roll == pytest.approx(np.sqrt(np.mean(run["roll"] ** 2)), rel=1e-12)
    assert s.rms_sideslip == pytest.approx(np.sqrt(np.mean(run["sideslip"] ** 2)), rel=1e-12)
    np.testing.assert_allclose(
        s.rms_slip_angle, np.sqrt(np.mean(run["slip_angle"] ** 2, 0)), rtol=1e-12
    )
    np.testing.assert_allclose(s.rms_wheel_roll, np.sqrt(np.mean(wroll**2, 0)), rtol=1e-12)
    np.testing.assert_allclose(s.max_abs_wheel_roll, np.abs(wroll).max(0))
    assert safety.summarize(dt, **run).rms_wheel_roll is None  # not tracked without it
    acc = safety.SafetyAccumulator(dt, track_wheel_roll=True)
    for k in range(n):
        acc.update(**{key: v[k] for key, v in run.items()}, wheel_roll=wroll[k])
    np.testing.assert_allclose(acc.summary().rms_wheel_roll, s.rms_wheel_roll, rtol=1e-9)
    with pytest.raises(ValueError, match="wheel_roll must be given"):
        acc.update(**{key: v[0] for key, v in run.items()})
    with pytest.raises(ValueError, match="wheel_roll must hold 6 values"):
        acc.update(**{key: v[0] for key, v in run.items()}, wheel_roll=np.zeros(4))


def test_reduced_chunks_keep_the_maxima_and_the_brakes_of_their_samples():
    """The env's fast path: maxima reduced per control step, brake temperatures at its end."""
    acc = safety.SafetyAccumulator(0.01, track_lateral_offset=False)
    assert acc.max_brake_temperature == -math.inf and acc.max_abs_ltr_axle == (0.0,) * 3
    acc.update_reduced(
        10,
        ltr_axle=np.array([0.2, 0.1, 0.3]),
        sideslip=0.01,
        roll=0.02,
        brake_temperature=np.full(6, 250.0),
    )
    acc.update_reduced(
        10,
        ltr_axle=np.array([0.1, 0.4, 0.1]),
        sideslip=0.005,
        roll=0.03,
        brake_temperature=np.array([270.0, *[250.0] * 5]),
    )
    assert acc.max_abs_ltr_axle == (0.2, 0.4, 0.3)
    assert acc.max_abs_sideslip == 0.01 and acc.max_abs_roll == 0.03
    assert acc.max_brake_temperature == 270.0
    s = acc.summary()
    assert s.n_samples == 20 and s.duration == pytest.approx(0.2)
    assert s.max_abs_ltr_axle == (0.2, 0.4, 0.3) and s.max_abs_roll == 0.03
    assert s.brakes.time_any_above_limit == pytest.approx(0.1)  # the second chunk: 10 x 0.01 s
    assert s.brakes.mean[0] == pytest.approx(260.0) and s.brakes.final[0] == 270.0
    # no tire data in reduced chunks: their statistics stay empty, not made up
    assert s.tires.rms_fx == (0.0,) * 6 and s.rms_lateral_acceleration == 0.0
