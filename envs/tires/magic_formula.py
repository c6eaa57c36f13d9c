"""Pac2002 Magic Formula (MF-Tyre 5.2 style), pure and combined slip, zero camber.

Equations follow Pacejka, *Tire and Vehicle Dynamics* (2nd ed., 2006), ch. 4.3.2 (the Pac2002
form used by ADAMS/Car .tir files). The seed paper validated its LuGre tire against a
self-fitted Pac2002 tire (its Fig. 19); we do the same with a published truck-tire set.

Sign convention: that of the .tir file (ISO-W). kappa = (omega r - v_x) / |v_x| (> 0 driving),
alpha given as tan(alpha) = v_y / |v_x| (v_y the lateral hub velocity, positive to the left),
so a positive alpha gives a negative F_y; M_z = -t F_y + M_zr + s F_x.
"""

from __future__ import annotations

import numpy as np

from truckgym.envs.tires.inputs import check_theta
from truckgym.envs.tires.lugre import Linearization, TireModel, _check_n_tires
from truckgym.envs.tires.params import MagicFormulaParams
from truckgym.envs.validation import broadcast, finite_array

_EPS = 1e-9


def _mf(b, c, e, x):
    bx = b * x
    return np.sin(c * np.arctan(bx - e * (bx - np.arctan(bx))))


def _weight(b, c, e, x, shift):
    """Pac2002 combined-slip cosine weighting G = cos(C atan(B x_s - ...)) / cos(... at shift)."""
    xs = x + shift
    g = np.cos(c * np.arctan(b * xs - e * (b * xs - np.arctan(b * xs))))
    g0 = np.cos(c * np.arctan(b * shift - e * (b * shift - np.arctan(b * shift))))
    return g / g0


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
    return _mf_forces(params, kappa, alpha, fz, th)


def _mf_forces(p: MagicFormulaParams, kappa, alpha, fz, theta):
    q = p.coeffs
    fz0 = p.fz_nominal
    r0 = p.unloaded_radius
    lmux = p.lmux * theta
    lmuy = p.lmuy * theta
    lky = p.lky
    dfz = (fz - fz0) / fz0
    on = fz > 0.0
    fzs = np.where(on, fz, fz0)  # shape factors stay finite for a lifted wheel; forces are zeroed

    # --- longitudinal, pure slip (4.E9-4.E18)
    shx = q["PHX1"] + q["PHX2"] * dfz
    kx = kappa + shx
    cx = q["PCX1"]
    mux = (q["PDX1"] + q["PDX2"] * dfz) * lmux
    dx = mux * fzs
    ex = np.minimum(
        (q["PEX1"] + q["PEX2"] * dfz + q["PEX3"] * dfz**2) * (1 - q["PEX4"] * np.sign(kx)), 1.0
    )
    kxk = fzs * (q["PKX1"] + q["PKX2"] * dfz) * np.exp(q["PKX3"] * dfz)  # slip stiffness [N]
    bx = kxk / (cx * dx + _EPS)
    svx = fzs * (q["PVX1"] + q["PVX2"] * dfz) * lmux
    fx0 = dx * _mf(bx, cx, ex, kx) + svx

    # --- lateral, pure slip (4.E19-4.E30), camber 0
    shy = q["PHY1"] + q["PHY2"] * dfz
    ay = alpha + shy
    cy = q["PCY1"]
    muy = (q["PDY1"] + q["PDY2"] * dfz) * lmuy
    dy = muy * fzs
    ey = np.minimum((q["PEY1"] + q["PEY2"] * dfz) * (1 - q["PEY3"] * np.sign(ay)), 1.0)
    kya = q["PKY1"] * fz0 * np.sin(2.0 * np.arctan(fzs / (q["PKY2"] * fz0))) * lky  # [N/rad]
    by = kya / (cy * dy + _EPS)
    svy = fzs * (q["PVY1"] + q["PVY2"] * dfz) * lmuy
    fy0 = dy * _mf(by, cy, ey, ay) + svy

    # --- combined slip (4.E50-4.E67)
    bxa = q["RBX1"] * np.cos(np.arctan(q["RBX2"] * kappa))
    exa = np.minimum(q["REX1"] + q["REX2"] * dfz, 1.0)
    fx = _weight(bxa, q["RCX1"], exa, alpha, q["RHX1"]) * fx0
    byk = q["RBY1"] * np.cos(np.arctan(q["RBY2"] * (alpha - q["RBY3"])))
    eyk = np.minimum(q["REY1"] + q["REY2"] * dfz, 1.0)
    shyk = q["RHY1"] + q["RHY2"] * dfz
    gyk = _weight(byk, q["RCY1"], eyk, kappa, shyk)
    dvyk = muy * fzs * (q["RVY1"] + q["RVY2"] * dfz) * np.cos(np.arctan(q["RVY4"] * alpha))
    svyk = dvyk * np.sin(q["RVY5"] * np.arctan(q["RVY6"] * kappa))
    fy_no_sv = gyk * fy0
    fy = fy_no_sv + svyk

    # --- aligning torque (4.E31-4.E49, 4.E71-4.E78), camber 0
    cos_a = 1.0 / np.sqrt(1.0 + alpha**2)  # cos(alpha) from tan(alpha)
    sht = q["QHZ1"] + q["QHZ2"] * dfz
    at = alpha + sht
    bt = (q["QBZ1"] + q["QBZ2"] * dfz + q["QBZ3"] * dfz**2) * lky / lmuy
    ct = q["QCZ1"]
    dt = fzs * (q["QDZ1"] + q["QDZ2"] * dfz) * r0 / fz0
    et = np.minimum(
        (q["QEZ1"] + q["QEZ2"] * dfz + q["QEZ3"] * dfz**2)
        * (1 + q["QEZ4"] * (2 / np.pi) * np.arctan(bt * ct * at)),
        1.0,
    )
    shf = shy + svy / (kya + _EPS)
    ar = alpha + shf
    br = q["QBZ9"] * lky / lmuy + q["QBZ10"] * by * cy
    dr = fzs * (q["QDZ6"] + q["QDZ7"] * dfz) * lmuy * r0
    ratio2 = (kxk / (kya + _EPS)) ** 2 * kappa**2
    at_eq = np.sqrt(at**2 + ratio2) * np.sign(at)
    ar_eq = np.sqrt(ar**2 + ratio2) * np.sign(ar)
    trail = (
        dt * np.cos(ct * np.arctan(bt * at_eq - et * (bt * at_eq - np.arctan(bt * at_eq)))) * cos_a
    )
    mzr = dr * np.cos(np.arctan(br * ar_eq)) * cos_a
    s = r0 * (q["SSZ1"] + q["SSZ2"] * (fy / fz0))
    mz = -trail * fy_no_sv + mzr + s * fx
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

    def reset(self, mask=None) -> None:
        """Stateless: nothing to reset."""

    def kernel_tables(self):
        """The constants of the compiled wheel step
        (:class:`truckgym.envs.tires._fast_mf.MagicFormulaTables`)."""
        from truckgym.envs.tires._fast_mf import MagicFormulaTables
        from truckgym.envs.tires.params import MF_COEFFICIENTS

        p = self.params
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

    def _eval(self, vrx, vry, omega_r, fz, theta):
        vx = omega_r - vrx  # [m/s] hub velocity along the wheel heading
        den = np.maximum(np.abs(vx), self.params.v_low)
        return _mf_forces(self.params, vrx / den, -vry / den, fz, theta)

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
