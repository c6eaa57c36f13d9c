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


#: (x, phi1, phi2, bernoulli_b, fitted_weight): mpmath at 50 digits, rounded to float64 once
#: (so the reference is exact to 1/2 ulp on any CPU; numpy's own exp/expm1 are not the oracle):
#:     mp.mp.dps = 50; x = mp.mpf(x)
#:     -mp.expm1(-x) / x, (x + mp.expm1(-x)) / x**2, x / mp.expm1(x), 1 / x - 1 / mp.expm1(x)
REFERENCE = [
    (1e-12, 0.9999999999995, 0.49999999999983336, 0.9999999999995, 0.4999999999999167),
    (1e-06, 0.9999995000001667, 0.499999833333375, 0.9999995000000833, 0.49999991666666666),
    (0.001, 0.9995001666250083, 0.4998333749916681, 0.999500083333332, 0.49991666666805556),
    (0.009, 0.9955134696795931, 0.4985033689341008, 0.9955067499908875, 0.49925000101249806),
    (0.00999, 0.9950215918910709, 0.49833915004295537, 0.9950133166611667, 0.4991675013847231),
    (0.0099999, 0.9950166747511097, 0.49833750826411893, 0.9950083831527792, 0.49916667638884393),
    (0.01, 0.9950166250831947, 0.49833749168053576, 0.9950083333194445, 0.49916666805555227),
    (0.0100001, 0.995016575415283, 0.49833747509695336, 0.9950082834861114, 0.4991666597222606),
    (0.1, 0.9516258196404043, 0.4837418035959573, 0.9508331944775049, 0.4916680552249504),
    (0.5, 0.7869386805747332, 0.4261226388505337, 0.7707470412683991, 0.45850591746320174),
    (1.0, 0.6321205588285577, 0.36787944117144233, 0.5819767068693265, 0.4180232931306736),
    (3.0, 0.3167376438773787, 0.22775411870754045, 0.15718708947376786, 0.2809376368420774),
    (30.0, 0.03333333333333022, 0.032222222222222326, 2.807286890652315e-12, 0.033333333333239755),
    (
        699.0,
        0.001430615164520744,
        0.0014285685047717872,
        1.8734164328786864e-301,
        0.001430615164520744,
    ),
    (
        701.0,
        0.0014265335235378032,
        0.0014244985256440259,
        2.542647780231715e-302,
        0.0014265335235378032,
    ),
]


def test_phi_functions_match_arbitrary_precision_references():
    # Both branches (the series below x = 1e-2, the expm1 formulas above) against exact values.
    # The tolerances are the functions' own accuracy with margin: phi1 and bernoulli_b lose a
    # few ulp; phi2 and fitted_weight cancel just above the switch (~2 eps / x, measured
    # 9e-15 and 3e-14 at x = 0.01), so 1e-12 there. bernoulli_b returns 0 above x = 700,
    # where the exact value is below 1e-300: an absolute tolerance for that one.
    x, *refs = (np.array(c) for c in zip(*REFERENCE, strict=True))
    np.testing.assert_allclose(phi1(x), refs[0], rtol=1e-13)
    np.testing.assert_allclose(phi2(x), refs[1], rtol=1e-12)
    np.testing.assert_allclose(bernoulli_b(x), refs[2], rtol=1e-13, atol=1e-300)
    np.testing.assert_allclose(fitted_weight(x), refs[3], rtol=1e-12)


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
        # piecewise polynomial integrands split at their kinks: exact to rounding (quad's error
        # estimates ~1e-14 and ~2e-15), but ask for the tolerances asserted below, not quad's
        # default epsrel of 1.5e-8
        tight = {"points": [zl, zr], "epsabs": 1e-14, "epsrel": 1e-12}
        area = quad(lambda t, zl=zl, zr=zr: trapezoid_density(zl, zr, t), 0, 1, **tight)
        assert area[0] == pytest.approx(1.0, rel=1e-12)
        ref = quad(
            lambda t, zl=zl, zr=zr: trapezoid_density(zl, zr, t) * (0.5 - t), 0.1, 0.9, **tight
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
        epsabs=1e-16,
        epsrel=1e-13,  # quad's default (1.5e-8) is looser than the 1e-9 asserted
        limit=200,
    )[0]
    assert q[0] == pytest.approx(ref, rel=1e-9, abs=1e-13)
