"""Wheel spin coupled implicitly to the tire (WheelSet): stability, locking, convergence."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from truckgym.envs.tires import WheelSet, make_tire_model, mf_forces, steady_state_forces
from truckgym.envs.vehicle.params import G

FZ, L = 35000.0, 0.239  # [N], [m]


def quarter_car(
    model,
    wheel,
    dt,
    brake_torque,
    theta=1.0,
    v0=20.0,
    grade=0.0,
    t_end=8.0,
    drive_torque=0.0,
    n_iter=3,
):
    """One wheel carrying FZ, with the mass FZ/g on it, braking on a slope ``grade`` (rad)."""
    mass = FZ / G
    ws = WheelSet(make_tire_model(model, 1), wheel, n_iter=n_iter)
    ws.reset(omega=v0 / wheel.radius)
    v, x = v0, 0.0
    rows = []
    for k in range(round(t_end / dt)):
        r = ws.step(dt, v, 0.0, FZ * np.cos(grade), L, drive_torque, brake_torque, theta)
        v += (r.fx[0] / mass - G * np.sin(grade)) * dt  # semi-implicit Euler for the body
        x += v * dt
        rows.append(((k + 1) * dt, v, ws.omega[0], r.fx[0], bool(r.locked[0])))
        if v <= 0.0 and grade == 0.0:
            break
    return np.array(rows, dtype=float), x


@pytest.mark.parametrize("model", ["lugre", "lugre_lumped", "magic_formula"])
@pytest.mark.parametrize("dt", [1 / 240, 1 / 100])
def test_hard_braking_is_stable_locks_and_slides_at_the_sliding_level(lugre, mf, wheel, model, dt):
    hist, _ = quarter_car(model, wheel, dt, brake_torque=30000.0)  # far above mu F_z r
    assert np.all(np.isfinite(hist))
    locked = hist[:, 4] > 0
    assert locked.any(), "a brake torque beyond the friction limit must lock the wheel"
    first = np.argmax(locked)
    assert hist[first, 0] < 0.2  # [s] locks almost at once
    assert np.all(hist[first:, 2] == 0.0)  # and stays locked: held, never spun backwards
    # while sliding, F_x is the full-sliding friction of the model at the current speed
    sliding = locked & (hist[:, 1] > 1.0)
    v = hist[sliding, 1]
    if model == "magic_formula":
        expected = np.full(v.shape, mf_forces(mf, -1.0, 0.0, FZ)[0])
    else:
        expected = steady_state_forces(lugre, v, 0.0, 0.0, FZ, L)[0]
    np.testing.assert_allclose(hist[sliding, 3][5:], expected[5:], rtol=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["lugre", "lugre_lumped", "magic_formula"])
@pytest.mark.parametrize("brake", [8000.0, 30000.0])  # below and beyond the lock limit
def test_braking_distance_converges_in_the_time_step(wheel, model, brake):
    """Braking from 20 m/s: distance at dt and dt/2 within the issue's 2 %, and three solver
    passes within 0.2 % of a fully converged solve (8 passes)."""
    dt = 1 / 240
    _, x1 = quarter_car(model, wheel, dt, brake)
    _, x2 = quarter_car(model, wheel, dt / 2, brake)
    assert x1 == pytest.approx(x2, rel=0.02)
    _, x3 = quarter_car(model, wheel, dt / 2, brake, n_iter=8)
    assert x2 == pytest.approx(x3, rel=2e-3)


def test_deceleration_never_exceeds_the_adhesion_limit(lugre, wheel):
    """Over any 0.1 s window the body decelerates at most theta mu_s g (+ the viscous term).

    Within one step the force can exceed it: when the bristles swing through their whole
    deflection range in one step, the damping term delta1 dz/dt carries the impulse
    delta1 dz F_n (a property of LuGre with constant delta1, not of the integrator; it is
    below 0.1 % of the body's momentum here)."""
    dt = 1 / 240
    n = round(0.1 / dt)
    for theta in (1.0, 0.15):  # dry, icy
        hist, x = quarter_car("lugre", wheel, dt, 30000.0, theta=theta, t_end=30.0)
        v = hist[:, 1]
        window = (v[:-n] - v[n:]) / (n * dt) / G  # [g]
        assert np.max(window) <= theta * lugre.mu_sx + lugre.delta2_x * 20.0
        assert 20.0**2 / (2 * x) / G < theta * lugre.mu_sx  # mean deceleration [g]


def test_parked_on_a_grade_lugre_holds_magic_formula_creeps(mf, wheel):
    """Pre-sliding bristles hold a braked wheel on a 10 % grade; MF's slip-based force cannot:
    with the slip floored at v_low the locked tire is a damper, kappa = v / v_low, so it creeps
    at the speed where F_x(kappa) balances gravity, about 0.45 m per minute."""
    grade = np.arctan(0.10)
    dt, t_end = 1 / 100, 60.0
    hist, x = quarter_car("lugre", wheel, dt, 30000.0, v0=0.0, grade=grade, t_end=t_end)
    assert abs(x) < 0.01  # [m] the parking criterion, for one wheel
    assert abs(hist[-1, 1]) < 1e-4
    _, x_mf = quarter_car("magic_formula", wheel, dt, 30000.0, v0=0.0, grade=grade, t_end=t_end)
    fzn = FZ * np.cos(grade)
    kappa = brentq(lambda k: float(mf_forces(mf, k, 0.0, fzn)[0]) - FZ * np.sin(grade), 0, 0.1)
    v_creep = kappa * mf.v_low  # [m/s]
    assert x_mf == pytest.approx(-v_creep * t_end, rel=0.02)  # 2 %: the start-up transient


def test_drive_torque_accelerates_and_free_spin_is_conserved(wheel):
    ws = WheelSet(make_tire_model("lugre", 2), wheel)
    ws.reset(omega=[10.0, 10.0])
    for _ in range(240):
        r = ws.step(1 / 240, [10.0 * wheel.radius] * 2, 0.0, [FZ, 0.0], L, [3000.0, 0.0], 0.0)
    assert r.fx[0] > 0  # traction on the loaded wheel
    assert ws.omega[1] == pytest.approx(10.0, rel=1e-12)  # lifted, no torque: spins on
    # a lifted wheel with drive torque: J domega/dt = T exactly
    ws.reset(omega=0.0)
    for _ in range(100):
        ws.step(0.01, 0.0, 0.0, 0.0, L, 200.0, 0.0)
    assert ws.omega[0] == pytest.approx(200.0 * 1.0 / wheel.spin_inertia, rel=1e-9)


def test_brake_cannot_drive_the_wheel_backwards(wheel):
    ws = WheelSet(make_tire_model("lugre", 1), wheel)
    ws.reset(omega=0.5)
    for _ in range(50):
        r = ws.step(1 / 240, 0.0, 0.0, FZ, L, 0.0, 1e5)
    assert ws.omega[0] == 0.0 and r.locked[0]
    assert abs(r.friction_torque[0]) < 1e5


def test_deterministic_and_validated(wheel):
    runs = [quarter_car("lugre", wheel, 1 / 240, 12000.0)[0] for _ in range(2)]
    np.testing.assert_array_equal(runs[0], runs[1])
    ws = WheelSet(make_tire_model("lugre", 6), wheel)
    with pytest.raises(ValueError, match="brake_torque"):
        ws.step(1 / 240, 10.0, 0.0, FZ, L, 0.0, -1.0)
    with pytest.raises(ValueError, match="vx"):
        ws.step(1 / 240, np.nan, 0.0, FZ, L)
    with pytest.raises(ValueError, match=r"\(6,\)"):
        ws.step(1 / 240, np.ones(4), 0.0, FZ, L)
    with pytest.raises(ValueError, match="n_iter"):
        WheelSet(make_tire_model("lugre", 6), wheel, n_iter=0)
    with pytest.raises(ValueError, match="tire model"):
        make_tire_model("bristles", 6)
