"""Pac2002 Magic Formula (MF-Tyre 5.2 style), pure and combined slip, zero camber.

Equations follow Pacejka, *Tire and Vehicle Dynamics* (2nd ed., 2006), ch. 4.3.2 (the Pac2002
form used by ADAMS/Car .tir files). The seed paper validated its LuGre tire against a
self-fitted Pac2002 tire (its Fig. 19); we do the same with a published truck-tire set.

Sign convention: that of the .tir file (ISO-W). kappa = (omega r - v_x) / |v_x| (> 0 driving),
alpha given as tan(alpha) = v_y / |v_x| (v_y the lateral hub velocity, positive to the left),
so a positive alpha gives a negative F_y; M_z = -t F_y + M_zr + s F_x.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba.extending import overload, register_jitable

from truckgym.envs.tires.inputs import check_theta
from truckgym.envs.tires.lugre import Linearization, TireModel, _check_n_tires
from truckgym.envs.tires.params import MF_COEFFICIENTS, MagicFormulaParams
from truckgym.envs.validation import broadcast, finite_array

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
    raise ImportError("magic_formula's coefficient indices do not follow MF_COEFFICIENTS")

_EPS = 1e-9


class MagicFormulaTables(NamedTuple):
    """The constants of :func:`mf_formula` and of the compiled wheel step
    (:func:`truckgym.envs.tires._fast_mf.mf_wheel_step`), from :func:`mf_tables`."""

    coeffs: np.ndarray  # (63,) the Pac2002 coefficients in MF_COEFFICIENTS' order
    fz_nominal: float  # [N] FNOMIN
    unloaded_radius: float  # [m]
    lmux: float  # [-] friction scaling, longitudinal (theta multiplies it)
    lmuy: float  # [-] lateral
    lky: float  # [-] cornering stiffness scaling
    v_low: float  # [m/s] floor of the slip denominators


def mf_tables(p: MagicFormulaParams) -> MagicFormulaTables:
    """The coefficients of ``p`` as the formula and the compiled wheel step read them."""
    coeffs = np.array([float(p.coeffs[k]) for k in MF_COEFFICIENTS])
    return MagicFormulaTables(
        coeffs,
        float(p.fz_nominal),
        float(p.unloaded_radius),
        float(p.lmux),
        float(p.lmuy),
        float(p.lky),
        float(p.v_low),
    )


# The formula below is written once for both paths: called from Python it runs on numpy arrays
# (the reference path), called from compiled code numba compiles it for scalars (the kernel of
# ``_fast_mf``). Its elementary functions are numpy's in Python and the scalar math module's in
# compiled code (libm's, which numba can hoist and share between expressions).


def _dual(array_func, scalar_func):
    """A function of one argument that is ``array_func`` called from Python and
    ``scalar_func`` compiled."""

    def func(x):
        return array_func(x)

    @overload(func, inline="always")
    def _compiled(x):
        return lambda x: scalar_func(x)

    return func


def _min(a, b):
    """np.minimum called from Python, the scalar min compiled."""
    return np.minimum(a, b)


@overload(_min, inline="always")
def _min_compiled(a, b):
    return lambda a, b: min(a, b)


@register_jitable(inline="always")
def _scalar_sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


_sin, _cos, _atan = _dual(np.sin, math.sin), _dual(np.cos, math.cos), _dual(np.arctan, math.atan)
_exp, _sqrt = _dual(np.exp, math.exp), _dual(np.sqrt, math.sqrt)
_sign = _dual(np.sign, _scalar_sign)


@register_jitable(inline="always")
def _mf(b, c, e, x):
    bx = b * x
    return _sin(c * _atan(bx - e * (bx - _atan(bx))))


@register_jitable(inline="always")
def _weight(b, c, e, x, shift):
    """Pac2002 combined-slip cosine weighting G = cos(C atan(B x_s - ...)) / cos(... at shift)."""
    xs = x + shift
    g = _cos(c * _atan(b * xs - e * (b * xs - _atan(b * xs))))
    g0 = _cos(c * _atan(b * shift - e * (b * shift - _atan(b * shift))))
    return g / g0


@register_jitable(inline="always")
def mf_formula(t, kappa, alpha, fzs, dfz, theta, full):
    """(F_x, F_y, M_z) of the tables ``t`` (:class:`MagicFormulaTables`) at slips ``kappa``,
    ``alpha`` (tan of the slip angle), the load ``fzs`` [N] as the shape factors take it (the
    caller zeroes the forces of a lifted wheel), dfz = (F_z - FNOMIN) / FNOMIN and adhesion
    ``theta``; with ``full`` False only F_x (F_y and M_z are 0)."""
    q = t.coeffs
    fz0 = t.fz_nominal
    r0 = t.unloaded_radius
    lmux = t.lmux * theta
    lmuy = t.lmuy * theta
    lky = t.lky

    # --- longitudinal, pure slip (4.E9-4.E18)
    shx = q[PHX1] + q[PHX2] * dfz
    kx = kappa + shx
    cx = q[PCX1]
    mux = (q[PDX1] + q[PDX2] * dfz) * lmux
    dx = mux * fzs
    ex = _min((q[PEX1] + q[PEX2] * dfz + q[PEX3] * dfz**2) * (1 - q[PEX4] * _sign(kx)), 1.0)
    kxk = fzs * (q[PKX1] + q[PKX2] * dfz) * _exp(q[PKX3] * dfz)  # slip stiffness [N]
    bx = kxk / (cx * dx + _EPS)
    svx = fzs * (q[PVX1] + q[PVX2] * dfz) * lmux
    fx0 = dx * _mf(bx, cx, ex, kx) + svx

    # --- combined slip, longitudinal (4.E50-4.E57)
    bxa = q[RBX1] * _cos(_atan(q[RBX2] * kappa))
    exa = _min(q[REX1] + q[REX2] * dfz, 1.0)
    fx = _weight(bxa, q[RCX1], exa, alpha, q[RHX1]) * fx0
    if not full:
        return fx, 0.0, 0.0

    # --- lateral, pure slip (4.E19-4.E30), camber 0
    shy = q[PHY1] + q[PHY2] * dfz
    ay = alpha + shy
    cy = q[PCY1]
    muy = (q[PDY1] + q[PDY2] * dfz) * lmuy
    dy = muy * fzs
    ey = _min((q[PEY1] + q[PEY2] * dfz) * (1 - q[PEY3] * _sign(ay)), 1.0)
    kya = q[PKY1] * fz0 * _sin(2.0 * _atan(fzs / (q[PKY2] * fz0))) * lky  # [N/rad]
    by = kya / (cy * dy + _EPS)
    svy = fzs * (q[PVY1] + q[PVY2] * dfz) * lmuy
    fy0 = dy * _mf(by, cy, ey, ay) + svy

    # --- combined slip, lateral (4.E58-4.E67)
    byk = q[RBY1] * _cos(_atan(q[RBY2] * (alpha - q[RBY3])))
    eyk = _min(q[REY1] + q[REY2] * dfz, 1.0)
    shyk = q[RHY1] + q[RHY2] * dfz
    gyk = _weight(byk, q[RCY1], eyk, kappa, shyk)
    dvyk = muy * fzs * (q[RVY1] + q[RVY2] * dfz) * _cos(_atan(q[RVY4] * alpha))
    svyk = dvyk * _sin(q[RVY5] * _atan(q[RVY6] * kappa))
    fy_no_sv = gyk * fy0
    fy = fy_no_sv + svyk

    # --- aligning torque (4.E31-4.E49, 4.E71-4.E78), camber 0
    cos_a = 1.0 / _sqrt(1.0 + alpha**2)  # cos(alpha) from tan(alpha)
    sht = q[QHZ1] + q[QHZ2] * dfz
    at = alpha + sht
    bt = (q[QBZ1] + q[QBZ2] * dfz + q[QBZ3] * dfz**2) * lky / lmuy
    ct = q[QCZ1]
    dt = fzs * (q[QDZ1] + q[QDZ2] * dfz) * r0 / fz0
    et = _min(
        (q[QEZ1] + q[QEZ2] * dfz + q[QEZ3] * dfz**2)
        * (1 + q[QEZ4] * (2 / np.pi) * _atan(bt * ct * at)),
        1.0,
    )
    shf = shy + svy / (kya + _EPS)
    ar = alpha + shf
    br = q[QBZ9] * lky / lmuy + q[QBZ10] * by * cy
    dr = fzs * (q[QDZ6] + q[QDZ7] * dfz) * lmuy * r0
    ratio2 = (kxk / (kya + _EPS)) ** 2 * kappa**2
    at_eq = _sqrt(at**2 + ratio2) * _sign(at)
    ar_eq = _sqrt(ar**2 + ratio2) * _sign(ar)
    trail = dt * _cos(ct * _atan(bt * at_eq - et * (bt * at_eq - _atan(bt * at_eq)))) * cos_a
    mzr = dr * _cos(_atan(br * ar_eq)) * cos_a
    s = r0 * (q[SSZ1] + q[SSZ2] * (fy / fz0))
    mz = -trail * fy_no_sv + mzr + s * fx
    return fx, fy, mz


def mf_forces(params: MagicFormulaParams, kappa, tan_alpha, fz, theta=1.0):
    """(F_x, F_y, M_z) [N, N, N m] for longitudinal slip ``kappa`` [-], ``tan_alpha`` [-] (the
    tangent of the slip angle), load ``fz`` [N] and road adhesion ``theta`` (scales LMUX, LMUY)."""
    kappa = finite_array("kappa", kappa)
    tan_alpha = finite_array("tan_alpha", tan_alpha)
    fz = finite_array("fz", fz)
    if np.any(fz < 0):
        raise ValueError(f"fz must be >= 0 (normal load, N), got {fz!r}")
    th = check_theta(theta)
    kappa, alpha, fz, th = broadcast(
        {"kappa": kappa, "tan_alpha": tan_alpha, "fz": fz, "theta": th}
    )
    return _mf_forces(mf_tables(params), kappa, alpha, fz, th)


def _mf_forces(t: MagicFormulaTables, kappa, alpha, fz, theta):
    fz0 = t.fz_nominal
    dfz = (fz - fz0) / fz0
    on = fz > 0.0
    fzs = np.where(on, fz, fz0)  # shape factors stay finite for a lifted wheel; forces are zeroed
    fx, fy, mz = mf_formula(t, kappa, alpha, fzs, dfz, theta, True)
    zero = np.zeros_like(fx)
    return np.where(on, fx, zero), np.where(on, fy, zero), np.where(on, mz, zero)


class MagicFormulaTire(TireModel):
    """Stateless Pac2002 tire behind the same two-stage interface as the LuGre models.

    Slip is computed with the hub speed floored at ``params.v_low`` (the .tir VXLOW idea), which
    turns the tire into a stiff damper near standstill: it cannot hold a parked vehicle, unlike
    LuGre's pre-sliding bristles. ``linearize`` returns the tangent of F_x in v_rx (central
    difference), which the wheel integrator solves implicitly; ``commit`` evaluates the exact
    forces at the final slip.
    """

    def __init__(self, params: MagicFormulaParams, n_tires: int):
        self.params = params
        self.n = _check_n_tires(n_tires)
        self._tables = mf_tables(params)

    def reset(self, mask=None) -> None:
        """Stateless: nothing to reset."""

    def kernel_tables(self) -> MagicFormulaTables:
        """The constants of the compiled wheel step (:class:`MagicFormulaTables`)."""
        return mf_tables(self.params)

    def _eval(self, vrx, vry, omega_r, fz, theta):
        vx = omega_r - vrx  # [m/s] hub velocity along the wheel heading
        den = np.maximum(np.abs(vx), self.params.v_low)
        return _mf_forces(self._tables, vrx / den, -vry / den, fz, theta)

    def linearize(self, dt, vrx, vry, omega_r, fz, patch_length, theta) -> Linearization:
        vx = omega_r - vrx
        h = 1e-6 * np.maximum(np.abs(vx), self.params.v_low)
        # Perturb v_rx at fixed hub velocity: omega r moves with it.
        fp = self._eval(vrx + h, vry, omega_r + h, fz, theta)[0]
        fm = self._eval(vrx - h, vry, omega_r - h, fz, theta)[0]
        f0x, f0y, _ = self._eval(vrx, vry, omega_r, fz, theta)
        fzs = np.where(fz > 0.0, fz, 1.0)
        bx = (fp - fm) / (2 * h) / fzs
        a = np.stack([f0x / fzs - bx * vrx, f0y / fzs])
        b = np.stack([bx, np.zeros_like(bx)])
        extra = {"vx": vx, "theta": theta}
        return Linearization(a, b, fz, patch_length, np.ones_like(fz), dt, extra)

    def commit(self, lin: Linearization, vrx, vry):
        omega_r = lin.extra["vx"] + vrx
        return self._eval(vrx, vry, omega_r, lin.fz, lin.extra["theta"])
