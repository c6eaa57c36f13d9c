"""Compiled (numba) kernel of the coupled wheel step with the Pac2002 Magic Formula tire.

The same scheme as :class:`truckgym.envs.tires.magic_formula.MagicFormulaTire` driven by
:class:`truckgym.envs.tires.wheel.WheelSet` (the numpy reference it is tested against): per pass,
the tangent of F_x in v_rx by the same central difference, then ``_fast_wheel``'s implicit spin
solve and secant update; the forces of the final slip evaluated exactly. The Magic Formula is
``magic_formula.mf_formula`` itself, compiled for scalars, so the kernel and numpy differ only
by the last-bit rounding of sin, cos, atan and exp (numpy's SIMD loops against libm), which the
difference quotient amplifies by 1/(2 h) (tested).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from truckgym.envs.tires._fast_wheel import finish_spin, spin_pass
from truckgym.envs.tires.magic_formula import MagicFormulaTables, mf_formula

__all__ = ["MagicFormulaTables", "empty_tables", "mf_forces_one", "mf_wheel_step"]


@njit(cache=True)
def mf_forces_one(t, kappa, alpha, fz, theta, full):
    """(F_x, F_y, M_z) of one tire, as ``magic_formula.mf_forces``; with ``full`` False only
    F_x (F_y and M_z are 0)."""
    if not fz > 0.0:
        return 0.0, 0.0, 0.0
    fz0 = t.fz_nominal
    return mf_formula(t, kappa, alpha, fz, (fz - fz0) / fz0, theta, full)


@njit(cache=True)
def _eval(t, vrx, vry, omega_r, fz, theta, full):
    """``MagicFormulaTire._eval``: slips with the hub speed floored at v_low."""
    vx = omega_r - vrx
    den = max(abs(vx), t.v_low)
    return mf_forces_one(t, vrx / den, -vry / den, fz, theta, full)


@njit(cache=True, inline="always")
def _mf_linearize(w, i, om_est, t):
    """``MagicFormulaTire.linearize`` of wheel ``i`` at the spin estimate ``om_est`` [rad/s]
    (for ``spin_pass``): the central difference of F_x in v_rx at fixed hub velocity."""
    fzi, th, vry = w.fz[i], w.theta[i], -w.vy[i]
    omega_r = om_est * w.radius[i]
    vrx = omega_r - w.vx[i]
    vx_hub = omega_r - vrx
    h = 1e-6 * max(abs(vx_hub), t.v_low)
    fp = _eval(t, vrx + h, vry, omega_r + h, fzi, th, False)[0]
    fm = _eval(t, vrx - h, vry, omega_r - h, fzi, th, False)[0]
    f0 = _eval(t, vrx, vry, omega_r, fzi, th, False)[0]
    fzs = fzi if fzi > 0.0 else 1.0
    bx = (fp - fm) / (2 * h) / fzs
    return f0 / fzs - bx * vrx, bx


@njit(cache=True)
def mf_wheel_step(w, omega, t, out):
    """One coupled step of all wheels with the Magic Formula tire (``wheel.py``'s scheme,
    ``MagicFormulaTire``'s linearisation): ``w`` :class:`truckgym.envs.tires._fast.WheelInputs`,
    ``omega`` (n,) advanced in place, ``t`` :class:`MagicFormulaTables`; writes fx, fy, mz,
    friction torque, held into ``out`` (5, n)."""
    for i in range(omega.shape[0]):
        est, spin, om_est = (omega[i], (0.0, 0.0)), (0.0, False, 0.0), omega[i]
        for it in range(w.n_iter):
            om_est = est[0]  # the spin estimate of this pass
            ax, bx = _mf_linearize(w, i, om_est, t)
            spin, est = spin_pass(w, i, omega, ax, bx, est, it)
        omega_r = om_est * w.radius[i]
        vx_hub = omega_r - (omega_r - w.vx[i])  # as linearised
        vrx = spin[0] * w.radius[i] - w.vx[i]
        out[0, i], out[1, i], out[2, i] = _eval(
            t, vrx, -w.vy[i], vx_hub + vrx, w.fz[i], w.theta[i], True
        )
        finish_spin(out, omega, i, spin, w.cap[i])


def empty_tables() -> MagicFormulaTables:
    """Stand-in tables of the right kinds, for a fused step whose tire is another model."""
    return MagicFormulaTables(np.zeros(63), 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
