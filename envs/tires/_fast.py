"""Compiled (numba) kernels of the coupled wheel step: the distributed LuGre tire
(:func:`distributed_wheel_step`) and the lumped one (:func:`lumped_wheel_step`); the Magic
Formula's is in ``_fast_mf.py``.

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
    i,
    dt,
    vrx,
    vry,
    w,
    fz,
    pl,
    theta,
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
):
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
    dt,
    vx,
    vy,
    fz,
    patch_length,
    drive,
    cap,
    theta,
    radius,
    inertia,
    n_iter,
    omega,
    z,
    mu_c,
    mu_s,
    v_s,
    alpha_s,
    d0,
    d1,
    d2,
    cell_lever,
    mz_xi,
    mz_k,
    mz_coef,
    q0,
    coef,
    out,
):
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


# --- the other tire models ---------------------------------------------------------------------
#
# The same coupled wheel-spin scheme as WheelSet's numpy path (``wheel.py``), one kernel per tire
# model; each mirrors its model's numpy ``linearize`` / ``commit`` expression by expression, so
# the two differ only by the rounding of the transcendental functions (numpy's SIMD loops
# against libm) and of a few sums. The spin solve and the secant update are shared.

#: kernel kinds (``WheelSet.kernel_kind``, the fused vehicle step's model switch)
KIND_DISTRIBUTED, KIND_LUMPED, KIND_MAGIC_FORMULA = 0, 1, 2


class WheelInputs(NamedTuple):
    """One step's inputs for the kernels of the lumped LuGre and Magic Formula tires (arrays
    (n,) float64, contiguous)."""

    dt: float  # [s]
    vx: np.ndarray  # [m/s] hub velocity along the wheel heading
    vy: np.ndarray  # [m/s] hub velocity to the left
    fz: np.ndarray  # [N] normal load
    patch_length: np.ndarray  # [m]
    drive: np.ndarray  # [N m] signed drive torque
    cap: np.ndarray  # [N m] friction capacity: brake + rolling resistance
    theta: np.ndarray  # [-] road adhesion
    radius: np.ndarray  # [m] rolling radius
    inertia: np.ndarray  # [kg m^2] spin inertia
    n_iter: int  # passes of the linearisation (WheelSet.n_iter)


@njit(cache=True)
def _phi2(x):
    """(x - 1 + exp(-x)) / x**2 as ``_math.phi2``."""
    if x < _SMALL:
        return 0.5 - x / 6.0 + x * x / 24.0 - x**3 / 120.0 + x**4 / 720.0 - x**5 / 5040.0
    if x > 700.0:
        return 0.0 if math.isinf(x) else 1.0 / x - 1.0 / (x * x)
    return (x + math.expm1(-x)) / (x * x)


@njit(cache=True)
def _spin(dt, inertia, omega, drive, cap, r, fz, vx, ax, bx):
    """Backward Euler for the spin with the affine F_x = F_n (ax + bx v_rx) and the set-valued
    friction torque |T_f| <= cap: (new spin, held, free torque)."""
    stiff = inertia / dt + r * r * fz * bx
    free = inertia / dt * omega + drive - r * fz * (ax - bx * vx)
    held = abs(free) <= cap
    om_new = 0.0 if held else (free - cap * math.copysign(1.0, free)) / stiff
    return om_new, held, free


@njit(cache=True)
def _secant(om_est, om_new, prev_est, prev_res, have_prev):
    """The next spin estimate (secant step on the fixed point), and the (estimate, residual) to
    keep for the next one."""
    res = om_new - om_est
    nxt = om_new
    if have_prev:
        d_est = om_est - prev_est
        d_res = res - prev_res
        if abs(d_res) > 1e-12 * (1.0 + abs(om_est)):
            nxt = om_est - res * d_est / d_res
    return nxt, om_est, res


@njit(cache=True)
def _moments(y, xi, n, coef):
    """R_n(y, xi) and R_n(y, xi) / y for one y, as ``_math.moments``."""
    x = y * xi
    if x < _SERIES_X:
        poly = 0.0
        for m in range(_N_SERIES):
            poly = poly * x + coef[m, n]
        return xi ** (n + 1) * x * poly, xi ** (n + 2) * poly
    xc = min(x, 745.0)
    tail = math.exp(-xc) * (1.0 + (xc if n >= 1 else 0.0) + (0.5 * xc * xc if n >= 2 else 0.0))
    fact = 2.0 if n == 2 else 1.0
    r = xi ** (n + 1) * (1.0 / (n + 1) - fact / x ** (n + 1) * (1.0 - tail))
    return r, (0.0 if math.isinf(y) else r / y)


class LumpedTables(NamedTuple):
    """The constants :func:`lumped_wheel_step` needs from a lumped LuGre tire
    (:meth:`truckgym.envs.tires.lugre.LumpedLuGre.kernel_tables` builds them)."""

    mu_c: np.ndarray  # (2,) Coulomb friction x, y [-]
    mu_s: np.ndarray  # (2,) static friction x, y [-]
    v_s: float  # [m/s] Stribeck velocity
    alpha_s: float  # [-] Stribeck exponent
    delta0: np.ndarray  # (2,) bristle stiffness [1/m]
    delta1: np.ndarray  # (2,) bristle damping [s/m]
    delta2: np.ndarray  # (2,) viscous friction [s/m]
    mz_xi: np.ndarray  # (K,) breakpoints of Q(y) = sum_k g_k R_{n_k}(y, xi_k)
    mz_n: np.ndarray  # (K,) their powers (int64)
    mz_g: np.ndarray  # (K,) their weights
    q0: float  # lever integral of the pressure profile
    coef: np.ndarray  # series coefficients of the moments


class _LumpedLin(NamedTuple):
    """Scratch of one linearisation of the lumped tire (arrays (2,): x, y)."""

    a: np.ndarray  # F / F_n = a + b v_r
    b: np.ndarray
    a_z: np.ndarray  # z_new = a_z + b_z v_r
    b_z: np.ndarray


@njit(cache=True)
def _lumped_linearize(dt, vrx, vry, omega_r, pl, theta, z, i, t, lin):
    """``LumpedLuGre.linearize`` for wheel ``i``; returns y_y (for M_z's trail)."""
    w = abs(omega_r)
    u = math.hypot(vrx, vry)
    stribeck = math.exp(-((u / t.v_s) ** t.alpha_s))  # the same for x and y
    y_lat = 0.0
    for d in range(2):
        tg = theta * (t.mu_c[d] + (t.mu_s[d] - t.mu_c[d]) * stribeck)
        y = pl * t.delta0[d] * u / (tg * w) if w > 0.0 else math.inf
        sigma = t.delta0[d] * u / tg if u > 0.0 else 0.0
        sigma_eff = (w / pl) / _phi2(y) if w > 0.0 else sigma
        decay = math.exp(-sigma_eff * dt)
        b_z = dt * _phi1(sigma_eff * dt)
        a_z = z[d, i] * decay
        k_new = t.delta0[d] + t.delta1[d] / dt
        lin.a[d] = k_new * a_z - t.delta1[d] / dt * z[d, i]
        lin.b[d] = k_new * b_z + t.delta2[d]
        lin.a_z[d] = a_z
        lin.b_z[d] = b_z
        if d == 1:
            y_lat = y
    return y_lat


@njit(cache=True)
def lumped_wheel_step(w, omega, z, t, out):
    """One coupled step of all wheels with the lumped LuGre tire (``wheel.py``'s scheme,
    ``LumpedLuGre``'s step): ``w`` :class:`WheelInputs`, ``omega`` (n,) and the bristles ``z``
    (2, n) advanced in place, ``t`` :class:`LumpedTables`; writes fx, fy, mz, friction torque,
    held into ``out`` (5, n)."""
    n = omega.shape[0]
    dt = w.dt
    lin = _LumpedLin(np.empty(2), np.empty(2), np.empty(2), np.empty(2))
    for i in range(n):
        r = w.radius[i]
        fzi = w.fz[i]
        vxi = w.vx[i]
        pl = w.patch_length[i] if fzi > 0.0 else 1.0
        vry = -w.vy[i]
        om_est = omega[i]
        prev_est = 0.0
        prev_res = 0.0
        om_new = 0.0
        held = False
        free = 0.0
        omega_r = 0.0
        y_lat = 0.0
        for it in range(w.n_iter):
            omega_r = om_est * r
            y_lat = _lumped_linearize(dt, omega_r - vxi, vry, omega_r, pl, w.theta[i], z, i, t, lin)
            om_new, held, free = _spin(
                dt, w.inertia[i], omega[i], w.drive[i], w.cap[i], r, fzi, vxi, lin.a[0], lin.b[0]
            )
            if it == w.n_iter - 1:
                break
            om_est, prev_est, prev_res = _secant(om_est, om_new, prev_est, prev_res, it > 0)
        vrx = om_new * r - vxi
        # M_z: the steady ratio of the aligning moment to the mean bristle force, Q / (1 - phi1)
        q = 0.0
        q_over_y = 0.0
        for k in range(t.mz_xi.shape[0]):
            rk, rk_y = _moments(y_lat, t.mz_xi[k], t.mz_n[k], t.coef)
            q += rk * t.mz_g[k]
            q_over_y += rk_y * t.mz_g[k]
        ratio = q / (1.0 - _phi1(y_lat)) if y_lat >= 1.0 else q_over_y / _phi2(y_lat)
        zx = lin.a_z[0] + lin.b_z[0] * vrx
        zy = lin.a_z[1] + lin.b_z[1] * vry
        out[0, i] = fzi * (lin.a[0] + lin.b[0] * vrx)
        out[1, i] = fzi * (lin.a[1] + lin.b[1] * vry)
        bristle = ratio * (t.delta0[1] * zy + t.delta1[1] * (zy - z[1, i]) / dt)
        direction = -1.0 if omega_r < 0.0 else 1.0
        out[2, i] = fzi * pl * direction * (bristle + t.delta2[1] * vry * t.q0)
        out[3, i] = free if held else w.cap[i] * math.copysign(1.0, free)
        out[4, i] = 1.0 if held else 0.0
        z[0, i] = zx if fzi > 0.0 else 0.0
        z[1, i] = zy if fzi > 0.0 else 0.0
        omega[i] = om_new


def empty_distributed() -> DistributedTables:
    """Stand-in tables of the right kinds, for a fused step whose tire is another model."""
    e1, e2 = np.zeros(0), np.zeros((0, 0))
    return DistributedTables(
        np.zeros(2),
        np.ones(2),
        1.0,
        1.0,
        np.zeros(2),
        np.zeros(2),
        np.zeros(2),
        e1,
        e1,
        np.zeros(0, np.int64),
        e2,
        0.0,
        np.zeros((_N_SERIES, 3)),
    )


def empty_lumped() -> LumpedTables:
    """Stand-in tables of the right kinds, for a fused step whose tire is another model."""
    return LumpedTables(
        np.zeros(2),
        np.ones(2),
        1.0,
        1.0,
        np.zeros(2),
        np.zeros(2),
        np.zeros(2),
        np.zeros(0),
        np.zeros(0, np.int64),
        np.zeros(0),
        0.0,
        np.zeros((_N_SERIES, 3)),
    )
