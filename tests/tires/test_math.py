"""The stable special functions against direct evaluation and independent quadrature."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from truckgym.envs.tires._math import (
    MzMoment,
    bernoulli_b,
    fitted_weight,
    lever_integral,
    moments,
    phi1,
    phi2,
    trapezoid_density,
)

X = np.array([0.0, 1e-12, 1e-6, 1e-3, 9.99e-3, 1e-2, 0.1, 0.5, 1.0, 3.0, 30.0, 699.0, 701.0, 1e6])


def test_phi_functions_match_direct_formulas_where_those_are_accurate():
    # includes points just below the switch to the series (1e-2), where the direct formulas
    # (with expm1) are still accurate to ~1e-13: the two branches join without a step.
    x = np.r_[X[(X > 0.05) & (X < 600)], 0.009, 0.0099999, 0.01]
    np.testing.assert_allclose(phi1(x), (1 - np.exp(-x)) / x, rtol=1e-13)
    # x + expm1(-x), not x - 1 + exp(-x): the oracle itself must not cancel near x = 0.01
    np.testing.assert_allclose(phi2(x), (x + np.expm1(-x)) / x**2, rtol=1e-12)
    np.testing.assert_allclose(bernoulli_b(x), x / np.expm1(x), rtol=1e-13)
    np.testing.assert_allclose(fitted_weight(x), 1 / x - 1 / np.expm1(x), rtol=1e-12)


def test_phi_functions_are_finite_with_the_right_limits():
    for f in (phi1, phi2, bernoulli_b, fitted_weight):
        y = f(X)
        assert np.all(np.isfinite(y))
    assert phi1(0.0) == 1.0 and phi2(0.0) == 0.5 and bernoulli_b(0.0) == 1.0
    assert fitted_weight(0.0) == 0.5
    assert phi1(np.inf) == 0.0 and phi2(np.inf) == 0.0 and bernoulli_b(np.inf) == 0.0
    assert fitted_weight(np.inf) == 0.0


@pytest.mark.parametrize("n", [0, 1, 2])
@pytest.mark.parametrize("y", [0.0, 1e-9, 0.3, 0.99, 1.01, 4.0, 50.0, 1e4])
@pytest.mark.parametrize("xi", [0.2, 0.8, 1.0])
def test_patch_moments_against_adaptive_quadrature(n, y, xi):
    r, r_over_y = moments(y, np.array([xi]), np.array([n]))
    # split off the boundary layer at t = 0 (width ~1/y) so that quad resolves it
    cut = min(xi / 2, 30.0 / y) if y > 0 else xi / 2
    ref = sum(
        quad(lambda t: t**n * -np.expm1(-y * t), a, b, epsabs=1e-16, epsrel=1e-13, limit=200)[0]
        for a, b in ((0.0, cut), (cut, xi))
    )
    assert r[0] == pytest.approx(ref, rel=1e-9, abs=1e-15)
    if y > 0:
        assert r_over_y[0] == pytest.approx(ref / y, rel=1e-9, abs=1e-300)


def test_moments_at_infinite_decay_rate_are_plain_polynomial_integrals():
    r, r_over_y = moments(np.inf, np.array([0.5, 1.0, 1.0]), np.array([0, 1, 2]))
    np.testing.assert_allclose(r, [0.5, 0.5, 1 / 3])
    np.testing.assert_array_equal(r_over_y, 0.0)


def test_trapezoid_has_unit_area_and_the_lever_integrals_are_exact():
    for zl, zr in [(0.2, 0.8), (0.0, 0.6), (0.3, 1.0), (0.0, 1.0)]:
        area = quad(lambda t, zl=zl, zr=zr: trapezoid_density(zl, zr, t), 0, 1, points=[zl, zr])
        assert area[0] == pytest.approx(1.0, rel=1e-12)
        ref = quad(
            lambda t, zl=zl, zr=zr: trapezoid_density(zl, zr, t) * (0.5 - t),
            0.1,
            0.9,
            points=[zl, zr],
        )[0]
        assert float(lever_integral(zl, zr, 0.1, 0.9)) == pytest.approx(ref, rel=1e-10, abs=1e-14)


@pytest.mark.parametrize("y", [0.0, 0.05, 2.0, 40.0, np.inf])
def test_mz_moment_against_quadrature(y):
    zl, zr = 0.15, 0.7  # asymmetric, so that Q(inf) = int w (1/2 - t) dt is not zero
    q, _ = MzMoment(zl, zr)(np.array([y]))
    decay = (lambda t: 1.0) if np.isinf(y) else (lambda t: -np.expm1(-y * t))
    ref = quad(
        lambda t: trapezoid_density(zl, zr, t) * (0.5 - t) * decay(t),
        0,
        1,
        points=[zl, zr],
        epsabs=1e-15,
    )[0]
    assert q[0] == pytest.approx(ref, rel=1e-9, abs=1e-13)
