"""Compiled (numba) kernel of the coupled wheel step with the Pac2002 Magic Formula tire.

The same scheme as :class:`truckgym.envs.tires.magic_formula.MagicFormulaTire` driven by
:class:`truckgym.envs.tires.wheel.WheelSet` (the numpy reference it is tested against): per pass,
the tangent of F_x in v_rx by the same central difference, the implicit spin solve and the
secant update of ``_fast``; the forces of the final slip evaluated exactly. The Magic Formula is
transcribed expression by expression from ``magic_formula._mf_forces`` (same operands, same
order), so the kernel and numpy differ only by the last-bit rounding of sin, cos, atan and exp
(numpy's SIMD loops against libm), which the difference quotient amplifies by 1/(2 h) (tested).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from truckgym.envs.tires._fast import _secant, _spin
from truckgym.envs.tires.params import MF_COEFFICIENTS

# indices into MagicFormulaTables.coeffs: MF_COEFFICIENTS' order (checked below)
(
    PCX1,
    PDX1,
    PDX2,
    PEX1,
    PEX2,
    PEX3,
    PEX4,
    PKX1,
    PKX2,
    PKX3,
    PHX1,
    PHX2,
    PVX1,
    PVX2,
    RBX1,
    RBX2,
    RCX1,
    REX1,
    REX2,
    RHX1,
    PCY1,
    PDY1,
    PDY2,
    PEY1,
    PEY2,
    PEY3,
    PKY1,
    PKY2,
    PHY1,
    PHY2,
    PVY1,
    PVY2,
    RBY1,
    RBY2,
    RBY3,
    RCY1,
    REY1,
    REY2,
    RHY1,
    RHY2,
    RVY1,
    RVY2,
    RVY4,
    RVY5,
    RVY6,
    QBZ1,
    QBZ2,
    QBZ3,
    QBZ9,
    QBZ10,
    QCZ1,
    QDZ1,
    QDZ2,
    QDZ6,
    QDZ7,
    QEZ1,
    QEZ2,
    QEZ3,
    QEZ4,
    QHZ1,
    QHZ2,
    SSZ1,
    SSZ2,
) = range(63)
if any(globals()[k] != i for i, k in enumerate(MF_COEFFICIENTS)) or len(MF_COEFFICIENTS) != 63:
    raise ImportError("_fast_mf's coefficient indices do not follow MF_COEFFICIENTS")

_EPS = 1e-9  # as magic_formula._EPS


class MagicFormulaTables(NamedTuple):
    """The constants :func:`mf_wheel_step` needs from a Magic Formula tire
    (:meth:`truckgym.envs.tires.magic_formula.MagicFormulaTire.kernel_tables` builds them)."""

    coeffs: np.ndarray  # (63,) the Pac2002 coefficients in MF_COEFFICIENTS' order
    fz_nominal: float  # [N] FNOMIN
    unloaded_radius: float  # [m]
    lmux: float  # [-] friction scaling, longitudinal (theta multiplies it)
    lmuy: float  # [-] lateral
    lky: float  # [-] cornering stiffness scaling
    v_low: float  # [m/s] floor of the slip denominators


@njit(cache=True)
def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@njit(cache=True)
def _curve(b, c, e, x):
    bx = b * x
    return math.sin(c * math.atan(bx - e * (bx - math.atan(bx))))


@njit(cache=True)
def _weight(b, c, e, x, shift):
    xs = x + shift
    g = math.cos(c * math.atan(b * xs - e * (b * xs - math.atan(b * xs))))
    g0 = math.cos(c * math.atan(b * shift - e * (b * shift - math.atan(b * shift))))
    return g / g0


@njit(cache=True)
def mf_forces_one(t, kappa, alpha, fz, theta, full):
    """(F_x, F_y, M_z) of one tire, as ``magic_formula._mf_forces``; with ``full`` False only
    F_x (F_y and M_z are 0)."""
    if not fz > 0.0:
        return 0.0, 0.0, 0.0
    q = t.coeffs
    fz0 = t.fz_nominal
    r0 = t.unloaded_radius
    lmux = t.lmux * theta
    lmuy = t.lmuy * theta
    lky = t.lky
    dfz = (fz - fz0) / fz0
    fzs = fz
    # longitudinal, pure slip
    shx = q[PHX1] + q[PHX2] * dfz
    kx = kappa + shx
    cx = q[PCX1]
    mux = (q[PDX1] + q[PDX2] * dfz) * lmux
    dx = mux * fzs
    ex = min((q[PEX1] + q[PEX2] * dfz + q[PEX3] * dfz**2) * (1 - q[PEX4] * _sign(kx)), 1.0)
    kxk = fzs * (q[PKX1] + q[PKX2] * dfz) * math.exp(q[PKX3] * dfz)
    bx = kxk / (cx * dx + _EPS)
    svx = fzs * (q[PVX1] + q[PVX2] * dfz) * lmux
    fx0 = dx * _curve(bx, cx, ex, kx) + svx
    # combined slip, longitudinal
    bxa = q[RBX1] * math.cos(math.atan(q[RBX2] * kappa))
    exa = min(q[REX1] + q[REX2] * dfz, 1.0)
    fx = _weight(bxa, q[RCX1], exa, alpha, q[RHX1]) * fx0
    if not full:
        return fx, 0.0, 0.0
    # lateral, pure slip
    shy = q[PHY1] + q[PHY2] * dfz
    ay = alpha + shy
    cy = q[PCY1]
    muy = (q[PDY1] + q[PDY2] * dfz) * lmuy
    dy = muy * fzs
    ey = min((q[PEY1] + q[PEY2] * dfz) * (1 - q[PEY3] * _sign(ay)), 1.0)
    kya = q[PKY1] * fz0 * math.sin(2.0 * math.atan(fzs / (q[PKY2] * fz0))) * lky
    by = kya / (cy * dy + _EPS)
    svy = fzs * (q[PVY1] + q[PVY2] * dfz) * lmuy
    fy0 = dy * _curve(by, cy, ey, ay) + svy
    # combined slip, lateral
    byk = q[RBY1] * math.cos(math.atan(q[RBY2] * (alpha - q[RBY3])))
    eyk = min(q[REY1] + q[REY2] * dfz, 1.0)
    shyk = q[RHY1] + q[RHY2] * dfz
    gyk = _weight(byk, q[RCY1], eyk, kappa, shyk)
    dvyk = muy * fzs * (q[RVY1] + q[RVY2] * dfz) * math.cos(math.atan(q[RVY4] * alpha))
    svyk = dvyk * math.sin(q[RVY5] * math.atan(q[RVY6] * kappa))
    fy_no_sv = gyk * fy0
    fy = fy_no_sv + svyk
    # aligning torque
    cos_a = 1.0 / math.sqrt(1.0 + alpha**2)
    sht = q[QHZ1] + q[QHZ2] * dfz
    at = alpha + sht
    bt = (q[QBZ1] + q[QBZ2] * dfz + q[QBZ3] * dfz**2) * lky / lmuy
    ct = q[QCZ1]
    dt = fzs * (q[QDZ1] + q[QDZ2] * dfz) * r0 / fz0
    et = min(
        (q[QEZ1] + q[QEZ2] * dfz + q[QEZ3] * dfz**2)
        * (1 + q[QEZ4] * (2 / np.pi) * math.atan(bt * ct * at)),
        1.0,
    )
    shf = shy + svy / (kya + _EPS)
    ar = alpha + shf
    br = q[QBZ9] * lky / lmuy + q[QBZ10] * by * cy
    dr = fzs * (q[QDZ6] + q[QDZ7] * dfz) * lmuy * r0
    ratio2 = (kxk / (kya + _EPS)) ** 2 * kappa**2
    at_eq = math.sqrt(at**2 + ratio2) * _sign(at)
    ar_eq = math.sqrt(ar**2 + ratio2) * _sign(ar)
    trail = dt * math.cos(ct * math.atan(bt * at_eq - et * (bt * at_eq - math.atan(bt * at_eq))))
    trail = trail * cos_a
    mzr = dr * math.cos(math.atan(br * ar_eq)) * cos_a
    s = r0 * (q[SSZ1] + q[SSZ2] * (fy / fz0))
    mz = -trail * fy_no_sv + mzr + s * fx
    return fx, fy, mz


@njit(cache=True)
def _eval(t, vrx, vry, omega_r, fz, theta, full):
    """``MagicFormulaTire._eval``: slips with the hub speed floored at v_low."""
    vx = omega_r - vrx
    den = max(abs(vx), t.v_low)
    return mf_forces_one(t, vrx / den, -vry / den, fz, theta, full)


@njit(cache=True)
def mf_wheel_step(w, omega, t, out):
    """One coupled step of all wheels with the Magic Formula tire (``wheel.py``'s scheme,
    ``MagicFormulaTire``'s linearisation): ``w`` :class:`truckgym.envs.tires._fast.WheelInputs`,
    ``omega`` (n,) advanced in place, ``t`` :class:`MagicFormulaTables`; writes fx, fy, mz,
    friction torque, held into ``out`` (5, n)."""
    n = omega.shape[0]
    dt = w.dt
    for i in range(n):
        r = w.radius[i]
        fzi = w.fz[i]
        vxi = w.vx[i]
        th = w.theta[i]
        vry = -w.vy[i]
        fzs = fzi if fzi > 0.0 else 1.0
        om_est = omega[i]
        prev_est = 0.0
        prev_res = 0.0
        om_new = 0.0
        held = False
        free = 0.0
        vx_hub = 0.0
        for it in range(w.n_iter):
            omega_r = om_est * r
            vrx = omega_r - vxi
            vx_hub = omega_r - vrx
            h = 1e-6 * max(abs(vx_hub), t.v_low)
            fp = _eval(t, vrx + h, vry, omega_r + h, fzi, th, False)[0]
            fm = _eval(t, vrx - h, vry, omega_r - h, fzi, th, False)[0]
            f0 = _eval(t, vrx, vry, omega_r, fzi, th, False)[0]
            bx = (fp - fm) / (2 * h) / fzs
            ax = f0 / fzs - bx * vrx
            om_new, held, free = _spin(
                dt, w.inertia[i], omega[i], w.drive[i], w.cap[i], r, fzi, vxi, ax, bx
            )
            if it == w.n_iter - 1:
                break
            om_est, prev_est, prev_res = _secant(om_est, om_new, prev_est, prev_res, it > 0)
        vrx = om_new * r - vxi
        fx, fy, mz = _eval(t, vrx, vry, vx_hub + vrx, fzi, th, True)
        out[0, i] = fx
        out[1, i] = fy
        out[2, i] = mz
        out[3, i] = free if held else w.cap[i] * math.copysign(1.0, free)
        out[4, i] = 1.0 if held else 0.0
        omega[i] = om_new


def empty_tables() -> MagicFormulaTables:
    """Stand-in tables of the right kinds, for a fused step whose tire is another model."""
    return MagicFormulaTables(np.zeros(63), 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
