"""Numerically stable building blocks shared by the tire models.

The LuGre steady state and the exponentially fitted patch discretisation are built from the
functions below. Each has a removable singularity (at zero slip or zero rolling speed); they are
evaluated with series where the direct formula would cancel, so the models are exact and finite
at standstill, in pure rolling and with a locked wheel.
"""

from __future__ import annotations

import math

import numpy as np

_SMALL = 1e-2  # below this argument the short series are used (truncation error < 1e-17)


def stribeck(mu_c, mu_s, v_s: float, alpha_s: float, speed):
    """Stribeck curve g(v) of the seed's Eq. (3) (as a friction coefficient)."""
    return mu_c + (mu_s - mu_c) * np.exp(-((np.abs(speed) / v_s) ** alpha_s))


def _split(x):
    x = np.asarray(x, dtype=float)
    return x, np.minimum(x, _SMALL), np.where(x < _SMALL, 1.0, np.minimum(x, 700.0))


def phi1(x):
    """(1 - exp(-x)) / x for x >= 0 (and x = inf); 1 at x = 0."""
    x, xs, xl = _split(x)
    series = (
        1.0
        - xs / 2.0
        + xs * xs / 6.0
        - xs**3 / 24.0
        + xs**4 / 120.0
        - xs**5 / 720.0
        + xs**6 / 5040.0
    )
    return np.where(
        x < _SMALL, series, np.where(x > 700.0, 1.0 / np.maximum(x, 1.0), -np.expm1(-xl) / xl)
    )


def phi2(x):
    """(x - 1 + exp(-x)) / x**2 for x >= 0 (and x = inf); 1/2 at x = 0."""
    x, xs, xl = _split(x)
    series = 0.5 - xs / 6.0 + xs * xs / 24.0 - xs**3 / 120.0 + xs**4 / 720.0 - xs**5 / 5040.0
    big = np.where(np.isinf(x), 0.0, 1.0 / np.maximum(x, 1.0) - 1.0 / np.maximum(x, 1.0) ** 2)
    return np.where(x < _SMALL, series, np.where(x > 700.0, big, (xl + np.expm1(-xl)) / (xl * xl)))


def bernoulli_b(x):
    """x / (exp(x) - 1) for x >= 0 (and inf); 1 at x = 0, 0 at x = inf."""
    x, xs, xl = _split(x)
    series = 1.0 - xs / 2.0 + xs * xs / 12.0 - xs**4 / 720.0
    return np.where(x < _SMALL, series, np.where(x > 700.0, 0.0, xl / np.expm1(xl)))


def fitted_weight(x):
    """1/x - 1/(exp(x) - 1): the weight of the left node in the exponentially fitted rule
    int_0^h z = h * (w z(0) + (1 - w) z(h)), exact for z = A + B exp(-x s / h). 1/2 at x = 0
    (trapezoid rule), 0 at x = inf (saturated profile)."""
    x, xs, xl = _split(x)
    series = 0.5 - xs / 12.0 + xs**3 / 720.0 - xs**5 / 30240.0
    return np.where(
        x < _SMALL,
        series,
        np.where(x > 700.0, 1.0 / np.maximum(x, 1.0), 1.0 / xl - 1.0 / np.expm1(xl)),
    )


# --- moments of the steady bristle profile -----------------------------------------------------
#
# With t = zeta / L in [0, 1] and y = L / C2 the steady deflection is z = C1 (1 - exp(-y t))
# (seed Eq. 13). Everything else needs R_n(y, xi) = int_0^xi t**n (1 - exp(-y t)) dt, n = 0..2:
#   R_n = xi**(n+1) [ 1/(n+1) - n!/x**(n+1) (1 - exp(-x) sum_{k<=n} x**k / k!) ],   x = y xi,
# cancelling for small x, where the alternating series
#   R_n = xi**(n+1) sum_{m>=1} (-1)**(m+1) x**m / (m! (n+m+1))
# is used instead (20 terms: truncation below 1e-19 for x < 1).

_N_SERIES = 20
_SERIES_X = 1.0
#: Horner coefficients of sum_m c_m x**(m-1), highest power first, one column per n.
SERIES_COEF = np.array(
    [
        [(-1) ** (m + 1) / (math.factorial(m) * (n + m + 1)) for n in range(3)]
        for m in range(_N_SERIES, 0, -1)
    ]
)


def moments(y, xi, n):
    """R_n(y, xi) and R_n(y, xi) / y for arrays ``xi`` and ``n`` (same shape K, n in 0..2).

    ``y`` (shape S, values in [0, inf]) broadcasts to a result of shape S + (K,).
    """
    y = np.asarray(y, dtype=float)[..., None]
    xi = np.asarray(xi, dtype=float)
    n = np.asarray(n, dtype=int)
    x = y * xi
    small = x < _SERIES_X
    xs = np.where(small, x, 0.0)
    poly = np.zeros(np.broadcast(xs, xi).shape)
    for row in SERIES_COEF[:, n]:
        poly = poly * xs + row
    r_series = xi ** (n + 1) * xs * poly
    r_over_y_series = xi ** (n + 2) * poly
    xd = np.where(small, 1.0, x)  # may be inf (a locked wheel): then R_n = xi**(n+1)/(n+1)
    xc = np.minimum(xd, 745.0)  # exp(-x) x**2 underflows to 0 beyond this anyway
    tail = np.exp(-xc) * (1.0 + xc * (n >= 1) + 0.5 * xc * xc * (n >= 2))
    fact = np.array([1.0, 1.0, 2.0])[n]
    r_direct = xi ** (n + 1) * (1.0 / (n + 1) - fact / xd ** (n + 1) * (1.0 - tail))
    r = np.where(small, r_series, r_direct)
    y_safe = np.where(small | np.isinf(y), 1.0, y)
    r_over_y = np.where(small, r_over_y_series, np.where(np.isinf(y), 0.0, r_direct / y_safe))
    return r, r_over_y


def trapezoid_pieces(zeta_l: float, zeta_r: float):
    """Polynomial pieces of w(t) (1/2 - t) on [0, 1], w the unit-area trapezoid of Eq. (16).

    Returns a list of (t0, t1, (c0, c1, c2)) with w(t)(1/2 - t) = c0 + c1 t + c2 t**2 on [t0, t1].
    """
    h = 2.0 / (1.0 + zeta_r - zeta_l)  # peak of the unit-area trapezoid: f_n,max L / F_n
    pieces = []
    if zeta_l > 0.0:  # rising edge h t / zeta_l
        k = h / zeta_l
        pieces.append((0.0, zeta_l, (0.0, 0.5 * k, -k)))
    pieces.append((zeta_l, zeta_r, (0.5 * h, -h, 0.0)))
    if zeta_r < 1.0:  # falling edge h (1 - t) / (1 - zeta_r)
        k = h / (1.0 - zeta_r)
        pieces.append((zeta_r, 1.0, (0.5 * k, -1.5 * k, k)))
    return pieces


def trapezoid_density(zeta_l: float, zeta_r: float, t):
    """Unit-area trapezoidal pressure w(t) of seed Eq. (16), t = zeta / L."""
    t = np.asarray(t, dtype=float)
    h = 2.0 / (1.0 + zeta_r - zeta_l)
    rise = h * t / zeta_l if zeta_l > 0 else np.full_like(t, h)
    fall = h * (1.0 - t) / (1.0 - zeta_r) if zeta_r < 1 else np.full_like(t, h)
    return np.where(t < zeta_l, rise, np.where(t <= zeta_r, h, fall))


def lever_integral(zeta_l: float, zeta_r: float, t0, t1):
    """Exact int_{t0}^{t1} w(t) (1/2 - t) dt (vectorised over the interval ends)."""
    t0 = np.asarray(t0, dtype=float)
    t1 = np.asarray(t1, dtype=float)
    total = np.zeros(np.broadcast(t0, t1).shape)
    for a, b, (c0, c1, c2) in trapezoid_pieces(zeta_l, zeta_r):
        lo = np.clip(t0, a, b)
        hi = np.clip(t1, a, b)
        total = total + c0 * (hi - lo) + c1 * (hi**2 - lo**2) / 2.0 + c2 * (hi**3 - lo**3) / 3.0
    return total


class MzMoment:
    """Q(y) = int_0^1 w(t)(1/2 - t)(1 - exp(-y t)) dt and Q(y)/y for the trapezoid of Eq. (16).

    Telescoping the pieces, Q = sum over breakpoints b and powers n of G[b, n] R_n(y, b).
    """

    def __init__(self, zeta_l: float, zeta_r: float):
        pieces = trapezoid_pieces(zeta_l, zeta_r)
        coef: dict[tuple[float, int], float] = {}
        for a, b, cs in pieces:
            for n, c in enumerate(cs):
                coef[(b, n)] = coef.get((b, n), 0.0) + c
                if a > 0.0:
                    coef[(a, n)] = coef.get((a, n), 0.0) - c
        keys = [k for k, v in coef.items() if v != 0.0]
        self._xi = np.array([k[0] for k in keys])
        self._n = np.array([k[1] for k in keys])
        self._g = np.array([coef[k] for k in keys])

    def terms(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The breakpoints b (float64), powers n (int64) and weights G[b, n] (float64) of the
        sum, contiguous copies (what the compiled lumped step reads)."""
        return (
            np.ascontiguousarray(self._xi, dtype=np.float64),
            np.ascontiguousarray(self._n, np.int64),
            np.ascontiguousarray(self._g, dtype=np.float64),
        )

    def __call__(self, y):
        r, r_over_y = moments(y, self._xi, self._n)
        return r @ self._g, r_over_y @ self._g
