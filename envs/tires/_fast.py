"""Compiled (numba) kernel of the coupled wheel step with the distributed LuGre tire.

The same scheme as :class:`truckgym.envs.tires.lugre.DistributedLuGre` driven by
:class:`truckgym.envs.tires.wheel.WheelSet` (which stay the readable reference implementation),
written as scalar loops so that one call does all six wheels without numpy's per-call overhead:
the vehicle calls it hundreds of times per simulated second. Two differences in arithmetic, not
in the scheme: the backward-Euler sweep is the O(N) recurrence z_j = p (z_j^n + dt v_r) +
c z_{j-1} rather than its Toeplitz-matrix form, and sums run in a different order; results
agree with the numpy path to ~1e-12 relative (tested).

numba is a dependency; :data:`AVAILABLE` stays for callers that ask.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from truckgym.envs.tires._math import _N_SERIES, _SERIES_X, _SMALL

AVAILABLE = True  # numba is a dependency: the kernel is always compiled


@njit(cache=True)
def _phi1(x):
    if x < _SMALL:
        return (
            1.0 - x / 2.0 + x * x / 6.0 - x**3 / 24.0 + x**4 / 120.0 - x**5 / 720.0 + x**6 / 5040.0
        )
    if x > 700.0:
        return 1.0 / x
    return -math.expm1(-x) / x


@njit(cache=True)
def _bernoulli(x):
    if x < _SMALL:
        return 1.0 - x / 2.0 + x * x / 12.0 - x**4 / 720.0
    if x > 700.0:
        return 0.0
    return x / math.expm1(x)


@njit(cache=True)
def _fitted_weight(x):
    if x < _SMALL:
        return 0.5 - x / 12.0 + x**3 / 720.0 - x**5 / 30240.0
    if x > 700.0:
        return 1.0 / x
    return 1.0 / x - 1.0 / math.expm1(x)


@njit(cache=True)
def _moment_hat(x, xi, n, coef):
    """R_n(x, xi) / (1 - exp(-x)) for one decay rate x (in cells) and end xi, stable."""
    xx = x * xi
    if math.isinf(x):
        return xi ** (n + 1) / (n + 1)
    if xx < _SERIES_X:
        poly = 0.0
        for m in range(_N_SERIES):
            poly = poly * xx + coef[m, n]
        if x >= 1.0:
            return xi ** (n + 1) * xx * poly / (-math.expm1(-min(x, 745.0)))
        return xi ** (n + 2) * poly / _phi1(x)  # (R / x) / phi1(x)
    xc = min(xx, 745.0)
    tail = math.exp(-xc) * (1.0 + (xc if n >= 1 else 0.0) + (0.5 * xc * xc if n >= 2 else 0.0))
    fact = 2.0 if n == 2 else 1.0
    r = xi ** (n + 1) * (1.0 / (n + 1) - fact / xx ** (n + 1) * (1.0 - tail))
    if x >= 1.0:
        return r / (-math.expm1(-min(x, 745.0)))
    return r / (x * _phi1(x))


@njit(cache=True)
def _linearize(
    i, dt, vrx, vry, w, fz, pl, theta, z, mu_c, mu_s, v_s, alpha_s, d0, d1, d2,
    a_nodes, b_nodes, ab, xs,
):  # fmt: skip
    """Affine force map F_d / F_n = ab[d, 0] + ab[d, 1] v_rd for wheel i; fills the node maps."""
    n_el = z.shape[2]
    u = math.hypot(vrx, vry)
    for d in range(2):
        tg = theta * (mu_c[d] + (mu_s[d] - mu_c[d]) * math.exp(-((u / v_s) ** alpha_s)))
        sigma = d0[d] * u / tg if u > 0.0 else 0.0
        if w > 0.0:
            x = pl * d0[d] * u / (tg * w) / n_el
            lam = w / (pl / n_el) * _bernoulli(x)
        else:
            x = math.inf
            lam = 0.0
        xs[d] = x
        p = 1.0 / (1.0 + dt * sigma + dt * lam)
        c = dt * lam * p
        acc_a = 0.0
        acc_b = 0.0
        sum_a = 0.0
        sum_b = 0.0
        sum_z = 0.0
        wa = 0.0 if math.isinf(x) else _fitted_weight(x)
        for j in range(n_el):
            acc_a = c * acc_a + z[d, i, j]
            acc_b = c * acc_b + 1.0
            a_nodes[d, j] = p * acc_a
            b_nodes[d, j] = p * dt * acc_b
            wt = (1.0 - wa) / n_el if j == n_el - 1 else 1.0 / n_el
            sum_a += wt * a_nodes[d, j]
            sum_b += wt * b_nodes[d, j]
            sum_z += wt * z[d, i, j]
        k_new = d0[d] + d1[d] / dt
        ab[d, 0] = k_new * sum_a - d1[d] / dt * sum_z
        ab[d, 1] = k_new * sum_b + d2[d]


@njit(cache=True)
def distributed_wheel_step(
    dt, vx, vy, fz, patch_length, drive, cap, theta, radius, inertia, n_iter,
    omega, z,
    mu_c, mu_s, v_s, alpha_s, d0, d1, d2,
    cell_lever, mz_xi, mz_k, mz_coef, q0, coef,
    out,
):  # fmt: skip
    """One coupled step for all wheels (see ``wheel.py`` for the scheme); updates ``omega`` and
    ``z`` in place and writes fx, fy, mz, friction torque, held into ``out`` (5, n)."""
    n = omega.shape[0]
    n_el = z.shape[2]
    a_nodes = np.empty((2, n_el))
    b_nodes = np.empty((2, n_el))
    ab = np.empty((2, 2))
    xs = np.empty(2)
    hat = np.empty(mz_xi.shape[0])
    for i in range(n):
        r = radius[i]
        fzi = fz[i]
        pl = patch_length[i] if fzi > 0.0 else 1.0
        vry = -vy[i]
        om_est = omega[i]
        prev_est = 0.0
        prev_res = 0.0
        have_prev = False
        om_new = 0.0
        held = False
        free = 0.0
        w_signed = 0.0
        for it in range(n_iter):
            vrx_est = om_est * r - vx[i]
            w_signed = om_est * r
            _linearize(
                i,
                dt,
                vrx_est,
                vry,
                abs(om_est * r),
                fzi,
                pl,
                theta[i],
                z,
                mu_c,
                mu_s,
                v_s,
                alpha_s,
                d0,
                d1,
                d2,
                a_nodes,
                b_nodes,
                ab,
                xs,
            )
            stiff = inertia[i] / dt + r * r * fzi * ab[0, 1]
            free = inertia[i] / dt * omega[i] + drive[i] - r * fzi * (ab[0, 0] - ab[0, 1] * vx[i])
            held = abs(free) <= cap[i]
            om_new = 0.0 if held else (free - cap[i] * math.copysign(1.0, free)) / stiff
            if it == n_iter - 1:
                break
            res = om_new - om_est
            if have_prev:
                d_est = om_est - prev_est
                d_res = res - prev_res
                if abs(d_res) > 1e-12 * (1.0 + abs(om_est)):
                    nxt = om_est - res * d_est / d_res
                else:
                    nxt = om_new
            else:
                nxt = om_new
            prev_est = om_est
            prev_res = res
            have_prev = True
            om_est = nxt
        vrx = om_new * r - vx[i]
        # commit: forces, aligning torque with the exponential sub-cell quadrature, state
        out[0, i] = fzi * (ab[0, 0] + ab[0, 1] * vrx)
        out[1, i] = fzi * (ab[1, 0] + ab[1, 1] * vry)
        x = xs[1]
        for m in range(mz_xi.shape[0]):
            hat[m] = _moment_hat(x, mz_xi[m], mz_k[m], coef)
        bristle = 0.0
        right_prev = 0.0
        for j in range(n_el):
            right = 0.0
            for m in range(mz_xi.shape[0]):
                right += mz_coef[j, m] * hat[m]
            left = cell_lever[j] - right
            zn = a_nodes[1, j] + b_nodes[1, j] * vry
            # node j-1 is the left end of cell j
            if j > 0:
                wprev = right_prev + left
                znp = a_nodes[1, j - 1] + b_nodes[1, j - 1] * vry
                bristle += wprev * (d0[1] * znp + d1[1] * (znp - z[1, i, j - 1]) / dt)
            right_prev = right
            if j == n_el - 1:
                bristle += right * (d0[1] * zn + d1[1] * (zn - z[1, i, j]) / dt)
        direction = -1.0 if w_signed < 0.0 else 1.0  # as linearised (leading edge)
        out[2, i] = fzi * pl * direction * (bristle + d2[1] * vry * q0)
        out[3, i] = free if held else cap[i] * math.copysign(1.0, free)
        out[4, i] = 1.0 if held else 0.0
        for d in range(2):
            vr = vrx if d == 0 else vry
            for j in range(n_el):
                z[d, i, j] = a_nodes[d, j] + b_nodes[d, j] * vr if fzi > 0.0 else 0.0
        omega[i] = om_new


class DistributedTables(NamedTuple):
    """The constant arrays :func:`distributed_wheel_step` needs from a distributed LuGre tire
    (:meth:`truckgym.envs.tires.lugre.DistributedLuGre.kernel_tables` builds them)."""

    mu_c: np.ndarray  # (2,) Coulomb friction x, y [-]
    mu_s: np.ndarray  # (2,) static friction x, y [-]
    v_s: float  # [m/s] Stribeck velocity
    alpha_s: float  # [-] Stribeck exponent
    delta0: np.ndarray  # (2,) bristle stiffness [1/m]
    delta1: np.ndarray  # (2,) bristle damping [s/m]
    delta2: np.ndarray  # (2,) viscous friction [s/m]
    cell_lever: np.ndarray  # (N,) M_z cell lever integrals
    mz_xi: np.ndarray  # M_z quadrature abscissae
    mz_k: np.ndarray  # their cells (int64)
    mz_coef: np.ndarray  # M_z cell coefficients
    q0: float  # lever integral of the pressure profile
    coef: np.ndarray  # series coefficients of the exponential integrals


def kernel_tables(model) -> DistributedTables:
    """``model.kernel_tables()`` (kept for callers of the function form)."""
    return model.kernel_tables()
