"""Compiled (numba) kernel of the coupled wheel step with the distributed LuGre tire
(:func:`distributed_wheel_step`); the lumped LuGre's is in ``_fast_lumped.py``, the Magic
Formula's in ``_fast_mf.py``, what they share (inputs, spin solve) in ``_fast_wheel.py``. The
names of those modules that callers import from here stay importable from here.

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

from truckgym.envs.tires._fast_lumped import LumpedTables, empty_lumped, lumped_wheel_step
from truckgym.envs.tires._fast_wheel import (
    KIND_DISTRIBUTED,
    KIND_LUMPED,
    KIND_MAGIC_FORMULA,
    LuGreTables,
    WheelInputs,
    _phi1,
    commit_slips,
    empty_lugre,
    finish_spin,
    patch_length,
    spin_pass,
)
from truckgym.envs.tires._math import _N_SERIES, _SERIES_X, _SMALL

AVAILABLE = True  # numba is a dependency: the kernel is always compiled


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


class DistributedTables(NamedTuple):
    """The constant arrays :func:`distributed_wheel_step` needs from a distributed LuGre tire
    (:meth:`truckgym.envs.tires.lugre.DistributedLuGre.kernel_tables` builds them)."""

    friction: LuGreTables
    cell_lever: np.ndarray  # (N,) M_z cell lever integrals
    mz_xi: np.ndarray  # M_z quadrature abscissae
    mz_k: np.ndarray  # their cells (int64)
    mz_coef: np.ndarray  # M_z cell coefficients
    q0: float  # lever integral of the pressure profile
    coef: np.ndarray  # series coefficients of the exponential integrals


class _Nodes(NamedTuple):
    """Scratch of one linearisation of the distributed tire (x, y rows)."""

    a: np.ndarray  # (2, N) z_new = a + b v_r at the nodes
    b: np.ndarray  # (2, N)
    ab: np.ndarray  # (2, 2) F_d / F_n = ab[d, 0] + ab[d, 1] v_rd
    x: np.ndarray  # (2,) decay of the steady profile over one cell


@njit(cache=True, inline="always")
def _linearize(wi, i, om_est, model):
    """``DistributedLuGre.linearize`` of wheel ``i`` at the spin estimate ``om_est`` [rad/s]
    (for ``spin_pass``, ``wi`` the :class:`WheelInputs`): the affine force map
    F_d / F_n = ab[d, 0] + ab[d, 1] v_rd into the scratch of ``model`` = (bristle nodes,
    :class:`DistributedTables`, :class:`_Nodes`); returns F_x's (ab[0, 0], ab[0, 1])."""
    z, t, s = model
    f = t.friction
    a_nodes, b_nodes, ab, xs = s
    n_el = z.shape[2]
    dt, pl, theta = wi.dt, patch_length(wi, i), wi.theta[i]
    omega_r = om_est * wi.radius[i]
    vrx, vry, w = omega_r - wi.vx[i], -wi.vy[i], abs(omega_r)
    u = math.hypot(vrx, vry)
    for d in range(2):
        tg = theta * (f.mu_c[d] + (f.mu_s[d] - f.mu_c[d]) * math.exp(-((u / f.v_s) ** f.alpha_s)))
        sigma = f.delta0[d] * u / tg if u > 0.0 else 0.0
        if w > 0.0:
            x = pl * f.delta0[d] * u / (tg * w) / n_el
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
        k_new = f.delta0[d] + f.delta1[d] / dt
        ab[d, 0] = k_new * sum_a - f.delta1[d] / dt * sum_z
        ab[d, 1] = k_new * sum_b + f.delta2[d]
    return ab[0, 0], ab[0, 1]


@njit(cache=True)
def distributed_wheel_step(w, omega, z, t, out):
    """One coupled step of all wheels with the distributed LuGre tire (see ``wheel.py`` for
    the scheme): ``w`` :class:`WheelInputs`, ``omega`` (n,) and the bristle nodes ``z``
    (2, n, N) advanced in place, ``t`` :class:`DistributedTables`; writes fx, fy, mz,
    friction torque, held into ``out`` (5, n)."""
    n = omega.shape[0]
    n_el = z.shape[2]
    dt = w.dt
    f = t.friction
    s = _Nodes(np.empty((2, n_el)), np.empty((2, n_el)), np.empty((2, 2)), np.empty(2))
    a_nodes, b_nodes, ab = s.a, s.b, s.ab
    mz_xi = t.mz_xi
    hat = np.empty(mz_xi.shape[0])
    model = (z, t, s)
    for i in range(n):
        est, spin, om_est = (omega[i], (0.0, 0.0)), (0.0, False, 0.0), omega[i]
        for it in range(w.n_iter):
            om_est = est[0]  # the spin estimate of this pass
            ax, bx = _linearize(w, i, om_est, model)
            spin, est = spin_pass(w, i, omega, ax, bx, est, it)
        fzi, pl, vry, vrx = commit_slips(w, i, spin)
        # commit: forces, aligning torque with the exponential sub-cell quadrature, state
        out[0, i] = fzi * (ab[0, 0] + ab[0, 1] * vrx)
        out[1, i] = fzi * (ab[1, 0] + ab[1, 1] * vry)
        x = s.x[1]
        for m in range(mz_xi.shape[0]):
            hat[m] = _moment_hat(x, mz_xi[m], t.mz_k[m], t.coef)
        bristle = 0.0
        right_prev = 0.0
        for j in range(n_el):
            right = 0.0
            for m in range(mz_xi.shape[0]):
                right += t.mz_coef[j, m] * hat[m]
            left = t.cell_lever[j] - right
            zn = a_nodes[1, j] + b_nodes[1, j] * vry
            # node j-1 is the left end of cell j
            if j > 0:
                wprev = right_prev + left
                znp = a_nodes[1, j - 1] + b_nodes[1, j - 1] * vry
                bristle += wprev * (f.delta0[1] * znp + f.delta1[1] * (znp - z[1, i, j - 1]) / dt)
            right_prev = right
            if j == n_el - 1:
                bristle += right * (f.delta0[1] * zn + f.delta1[1] * (zn - z[1, i, j]) / dt)
        direction = -1.0 if om_est * w.radius[i] < 0.0 else 1.0  # as linearised (leading edge)
        out[2, i] = fzi * pl * direction * (bristle + f.delta2[1] * vry * t.q0)
        finish_spin(out, omega, i, spin, w.cap[i])
        for d in range(2):
            vr = vrx if d == 0 else vry
            for j in range(n_el):
                z[d, i, j] = a_nodes[d, j] + b_nodes[d, j] * vr if fzi > 0.0 else 0.0


def kernel_tables(model) -> DistributedTables:
    """``model.kernel_tables()`` (kept for callers of the function form)."""
    return model.kernel_tables()


def empty_distributed() -> DistributedTables:
    """Stand-in tables of the right kinds, for a fused step whose tire is another model."""
    e1 = np.zeros(0)
    return DistributedTables(
        empty_lugre(),
        e1,
        e1,
        np.zeros(0, np.int64),
        np.zeros((0, 0)),
        0.0,
        np.zeros((_N_SERIES, 3)),
    )


__all__ = [
    "AVAILABLE",
    "KIND_DISTRIBUTED",
    "KIND_LUMPED",
    "KIND_MAGIC_FORMULA",
    "DistributedTables",
    "LuGreTables",
    "LumpedTables",
    "WheelInputs",
    "distributed_wheel_step",
    "empty_distributed",
    "empty_lumped",
    "kernel_tables",
    "lumped_wheel_step",
]
