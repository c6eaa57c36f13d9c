"""Compiled (numba) kernel of the coupled wheel step with the lumped LuGre tire.

The same scheme as :class:`truckgym.envs.tires.lugre.LumpedLuGre` driven by
:class:`truckgym.envs.tires.wheel.WheelSet` (the numpy reference it is tested against), one
mean bristle deflection per direction and wheel; the spin solve is ``_fast_wheel``'s.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from truckgym.envs.tires._fast_wheel import (
    LuGreTables,
    _phi1,
    _phi2,
    commit_slips,
    empty_lugre,
    finish_spin,
    patch_length,
    spin_pass,
)
from truckgym.envs.tires._math import _N_SERIES, _SERIES_X


class LumpedTables(NamedTuple):
    """The constants :func:`lumped_wheel_step` needs from a lumped LuGre tire
    (:meth:`truckgym.envs.tires.lugre.LumpedLuGre.kernel_tables` builds them)."""

    friction: LuGreTables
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
    y: np.ndarray  # the slip parameter y = L delta0 u / (g w) (M_z's trail uses y's y)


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


@njit(cache=True, inline="always")
def _lumped_linearize(wi, i, om_est, model):
    """``LumpedLuGre.linearize`` for wheel ``i`` at the spin estimate ``om_est`` [rad/s]
    (for ``spin_pass``; ``wi`` the ``WheelInputs``, ``model`` = (bristles,
    :class:`LumpedTables`, :class:`_LumpedLin` scratch, which it fills)); returns F_x's a, b."""
    z, t, lin = model
    f = t.friction
    dt, pl, theta = wi.dt, patch_length(wi, i), wi.theta[i]
    omega_r = om_est * wi.radius[i]
    vrx, vry, w = omega_r - wi.vx[i], -wi.vy[i], abs(omega_r)
    u = math.hypot(vrx, vry)
    stribeck = math.exp(-((u / f.v_s) ** f.alpha_s))  # the same for x and y
    for d in range(2):
        tg = theta * (f.mu_c[d] + (f.mu_s[d] - f.mu_c[d]) * stribeck)
        y = pl * f.delta0[d] * u / (tg * w) if w > 0.0 else math.inf
        sigma = f.delta0[d] * u / tg if u > 0.0 else 0.0
        sigma_eff = (w / pl) / _phi2(y) if w > 0.0 else sigma
        decay = math.exp(-sigma_eff * dt)
        b_z = dt * _phi1(sigma_eff * dt)
        a_z = z[d, i] * decay
        k_new = f.delta0[d] + f.delta1[d] / dt
        lin.a[d] = k_new * a_z - f.delta1[d] / dt * z[d, i]
        lin.b[d] = k_new * b_z + f.delta2[d]
        lin.a_z[d] = a_z
        lin.b_z[d] = b_z
        lin.y[d] = y
    return lin.a[0], lin.b[0]


@njit(cache=True)
def lumped_wheel_step(w, omega, z, t, out):
    """One coupled step of all wheels with the lumped LuGre tire (``wheel.py``'s scheme,
    ``LumpedLuGre``'s step): ``w`` :class:`~truckgym.envs.tires._fast_wheel.WheelInputs`,
    ``omega`` (n,) and the bristles ``z`` (2, n) advanced in place, ``t``
    :class:`LumpedTables`; writes fx, fy, mz, friction torque, held into ``out`` (5, n)."""
    n = omega.shape[0]
    dt = w.dt
    f = t.friction
    lin = _LumpedLin(np.empty(2), np.empty(2), np.empty(2), np.empty(2), np.empty(2))
    model = (z, t, lin)
    for i in range(n):
        est, spin, om_est = (omega[i], (0.0, 0.0)), (0.0, False, 0.0), omega[i]
        for it in range(w.n_iter):
            om_est = est[0]  # the spin estimate of this pass
            ax, bx = _lumped_linearize(w, i, om_est, model)
            spin, est = spin_pass(w, i, omega, ax, bx, est, it)
        fzi, pl, vry, vrx = commit_slips(w, i, spin)
        # M_z: the steady ratio of the aligning moment to the mean bristle force, Q / (1 - phi1)
        y_lat = lin.y[1]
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
        bristle = ratio * (f.delta0[1] * zy + f.delta1[1] * (zy - z[1, i]) / dt)
        direction = -1.0 if om_est * w.radius[i] < 0.0 else 1.0
        out[2, i] = fzi * pl * direction * (bristle + f.delta2[1] * vry * t.q0)
        finish_spin(out, omega, i, spin, w.cap[i])
        z[0, i] = zx if fzi > 0.0 else 0.0
        z[1, i] = zy if fzi > 0.0 else 0.0


def empty_lumped() -> LumpedTables:
    """Stand-in tables of the right kinds, for a fused step whose tire is another model."""
    e1 = np.zeros(0)
    return LumpedTables(empty_lugre(), e1, np.zeros(0, np.int64), e1, 0.0, np.zeros((_N_SERIES, 3)))
