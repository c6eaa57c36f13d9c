"""The compiled wheel steps of the lumped LuGre and Magic Formula tires against their numpy
references (``WheelSet(..., backend="numpy")``, ``LumpedLuGre`` / ``MagicFormulaTire``).

Tolerances, relative to each quantity's natural scale (|x| plus F_z for forces, F_z L for M_z,
the cap for the friction torque, 1 rad/s plus |v_x| / r for the spin):

* lumped LuGre, 1e-12: the kernel evaluates the same expressions in the same order; what can
  differ is the last bit of exp / pow (numpy's SIMD loops against libm, CPU-dependent) and the
  order of the M_z moment sum (numpy's dot product), whose terms cancel in full sliding (there
  M_z's bristle part is Q(inf) = Q_0 ~ 0 for the symmetric trapezoid);
* Magic Formula, 1e-8: the same, but F_x's tangent is a central difference with
  h = 1e-6 max(|v_x|, v_low), which turns one ulp of F_x into 2.2e-16 |F_x| / (2 h F_z)
  ~ 1e-10 s/m of the tangent, and the spin solve carries that as r^2 F_z db / (J / dt)
  ~ 1e-9 of the spin (both measure 0 on the machines we ran: numpy and libm agree there).
"""

from __future__ import annotations

import numpy as np
import pytest

from truckgym.envs.tires import WheelSet, _fast, make_tire_model

DT, L, R = 1 / 240, 0.24, 0.5
RTOL = {"lugre_lumped": 1e-12, "magic_formula": 1e-8}
MODELS = ("lugre_lumped", "magic_formula")


def _pair(model, wheel, n):
    ref = WheelSet(make_tire_model(model, n), wheel, backend="numpy")
    fast = WheelSet(make_tire_model(model, n), wheel, backend="numba")
    assert fast.backend == "numba" and ref.backend == "numpy"
    return ref, fast


def _worst(a, b, fz, cap, vx, radius):
    """The largest scaled difference of two WheelSteps (module docstring)."""
    scales = {
        "fx": fz,
        "fy": fz,
        "mz": fz * L,
        "friction_torque": cap,
        "omega": 1.0 + np.abs(vx) / radius,
    }
    worst = 0.0
    for name, scale in scales.items():
        x, y = getattr(a, name), getattr(b, name)
        assert np.all(np.isfinite(y)), name
        worst = max(worst, float(np.max(np.abs(x - y) / (np.abs(x) + scale + 1e-300))))
    np.testing.assert_array_equal(a.locked, b.locked)
    return worst


def _random_state(rng, n):
    """Wheel inputs over the whole range: forwards and in reverse, near standstill (below the
    Magic Formula's v_low), sliding both ways, locked by the brake, off the road."""
    vx = rng.choice([-1.0, 1.0], n) * rng.choice([25.0, 5.0, 0.5, 0.05], n) * rng.uniform(0, 1, n)
    slip = rng.choice([0.0, 0.02, 0.3, 1.0, -1.0, -3.0], n) * rng.uniform(0, 1, n)
    omega = vx * (1.0 + slip) / R
    omega[rng.uniform(size=n) < 0.15] = 0.0  # locked wheels
    vy = rng.uniform(-1.0, 1.0, n) * rng.choice([0.0, 0.05, 1.0], n)
    fz = rng.uniform(0.0, 60000.0, n)
    fz[rng.uniform(size=n) < 0.15] = 0.0  # off the road
    drive = rng.uniform(-8000.0, 8000.0, n) * (rng.uniform(size=n) < 0.5)
    brake = rng.uniform(0.0, 40000.0, n) * (rng.uniform(size=n) < 0.5)  # locks some wheels
    theta = rng.uniform(0.1, 1.2, n)
    return omega, vx, vy, fz, drive, brake, theta


@pytest.mark.skipif(not _fast.AVAILABLE, reason="numba not installed")
@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("n_iter", [1, 3])
def test_single_steps_match_the_numpy_reference_from_random_states(model, wheel, n_iter):
    rng = np.random.default_rng(11)
    n = 8
    worst = 0.0
    seen_held = seen_lifted = seen_reverse = 0
    for _ in range(400):
        ref = WheelSet(make_tire_model(model, n), wheel, n_iter=n_iter, backend="numpy")
        fast = WheelSet(make_tire_model(model, n), wheel, n_iter=n_iter)
        omega, vx, vy, fz, drive, brake, theta = _random_state(rng, n)
        for ws in (ref, fast):
            ws.reset(omega)
        if model == "lugre_lumped":  # bristles anywhere in their range, both ways
            z = rng.uniform(-0.02, 0.02, (2, n))
            ref.model.z[...] = z
            fast.model.z[...] = z
        radius = rng.uniform(0.45, 0.55, n)
        args = (DT, vx, vy, fz, L, drive, brake, theta)
        a = ref.step(*args, radius=radius)
        b = fast.step(*args, radius=radius)
        cap = brake + wheel.rolling_resistance * fz * radius
        worst = max(worst, _worst(a, b, fz, cap, vx, radius))
        if model == "lugre_lumped":
            np.testing.assert_allclose(fast.model.z, ref.model.z, rtol=1e-12, atol=1e-16)
            assert np.all(fast.model.z[:, fz == 0.0] == 0.0)  # off the road: relaxed
        seen_held += int(np.sum(a.locked))
        seen_lifted += int(np.sum(fz == 0.0))
        seen_reverse += int(np.sum((vx < 0) & (a.omega < 0)))
    assert worst < RTOL[model], worst
    assert min(seen_held, seen_lifted, seen_reverse) > 50  # every regime was exercised


@pytest.mark.skipif(not _fast.AVAILABLE, reason="numba not installed")
@pytest.mark.parametrize("model", MODELS)
def test_kernel_matches_the_numpy_path_through_traction_braking_locking_and_lift_off(model, wheel):
    """600 coupled steps with the state carried over (as the test of the distributed kernel in
    test_fast.py): a slowing truck's wheels driven, braked until they lock, lifted now and then,
    and a last stretch in reverse."""
    rng = np.random.default_rng(3)
    ref, fast = _pair(model, wheel, 6)
    for ws in (ref, fast):
        ws.reset(omega=37.0)
    worst = 0.0
    for k in range(600):
        vx = 20.0 - k * 0.04 + rng.uniform(-0.1, 0.1, 6)  # slows down, stops, reverses
        vy = rng.uniform(-0.5, 0.5, 6)
        fz = rng.uniform(0.0, 45000.0, 6)
        fz[k % 6] = 0.0 if k % 40 == 0 else fz[k % 6]  # wheels leave the road now and then
        drive = rng.uniform(-2000.0, 3000.0, 6) * (-1.0 if k > 520 else 1.0)
        brake = (280 < k < 500) * rng.uniform(0.0, 30000.0, 6)  # locks some wheels
        theta = rng.uniform(0.2, 1.2, 6)
        args = (DT, vx, vy, fz, L, drive, brake, theta)
        a, b = ref.step(*args, radius=R), fast.step(*args, radius=R)
        cap = brake + wheel.rolling_resistance * fz * R
        worst = max(worst, _worst(a, b, fz, cap, vx, R))
    assert np.any(a.omega < 0.0)  # it did reverse
    # rounding differences only, carried along by the spin and the bristles
    assert worst < 1e3 * RTOL[model], worst
    if model == "lugre_lumped":
        np.testing.assert_allclose(fast.model.z, ref.model.z, rtol=1e-9, atol=1e-15)


@pytest.mark.parametrize("model", MODELS)
def test_compiled_and_numpy_wheels_hold_and_lock_alike_at_standstill(model, wheel):
    """Parked with the brake on, zero speed, zero spin: held, no creep of the spin."""
    ref, fast = _pair(model, wheel, 3)
    zero = np.zeros(3)
    args = (DT, zero, zero, np.array([30000.0, 0.0, 10000.0]), L, zero, np.full(3, 5000.0), 1.0)
    for _ in range(5):
        a, b = ref.step(*args, radius=R), fast.step(*args, radius=R)
    np.testing.assert_array_equal(a.locked, b.locked)
    assert b.locked.all() and np.all(b.omega == 0.0)
    for name in ("fx", "fy", "mz", "friction_torque"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-12, atol=1e-9)
