"""What the compiled (numba) wheel kernels share: the step's inputs, the LuGre friction
constants, the model switch, two stable scalar functions and the coupled spin solve.

The kernels -- ``_fast.py`` (distributed LuGre), ``_fast_lumped.py`` (lumped LuGre) and
``_fast_mf.py`` (Magic Formula) -- are the scheme of :class:`truckgym.envs.tires.wheel.WheelSet`
written as scalar loops over the wheels, so that one call does all of them without numpy's
per-call overhead (the vehicle calls them hundreds of times per simulated second). Each mirrors
its model's numpy ``linearize`` / ``commit`` expression by expression, so the two differ only by
the rounding of the transcendental functions (numpy's SIMD loops against libm) and of a few
sums. The spin solve (:func:`spin_pass`) is the part they have in common: per wheel,
``n_iter`` passes of the model's linearisation at a spin estimate, each followed by it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from truckgym.envs.tires._math import _SMALL

#: kernel kinds (``WheelSet.kernel_kind``, the fused vehicle step's model switch)
KIND_DISTRIBUTED, KIND_LUMPED, KIND_MAGIC_FORMULA = 0, 1, 2


class WheelInputs(NamedTuple):
    """One step's inputs for the wheel kernels (arrays (n,) float64, contiguous)."""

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


class LuGreTables(NamedTuple):
    """The friction and bristle constants of a LuGre tire, x then y (the first field of the
    kernel tables of both LuGre models)."""

    mu_c: np.ndarray  # (2,) Coulomb friction x, y [-]
    mu_s: np.ndarray  # (2,) static friction x, y [-]
    v_s: float  # [m/s] Stribeck velocity
    alpha_s: float  # [-] Stribeck exponent
    delta0: np.ndarray  # (2,) bristle stiffness [1/m]
    delta1: np.ndarray  # (2,) bristle damping [s/m]
    delta2: np.ndarray  # (2,) viscous friction [s/m]


def empty_lugre() -> LuGreTables:
    """Stand-in constants of the right kinds, for the tables of a model a step does not use."""
    return LuGreTables(np.zeros(2), np.ones(2), 1.0, 1.0, np.zeros(2), np.zeros(2), np.zeros(2))


@njit(cache=True)
def _phi1(x):
    """(1 - exp(-x)) / x as ``_math.phi1``."""
    if x < _SMALL:
        return (
            1.0 - x / 2.0 + x * x / 6.0 - x**3 / 24.0 + x**4 / 120.0 - x**5 / 720.0 + x**6 / 5040.0
        )
    if x > 700.0:
        return 1.0 / x
    return -math.expm1(-x) / x


@njit(cache=True)
def _phi2(x):
    """(x - 1 + exp(-x)) / x**2 as ``_math.phi2``."""
    if x < _SMALL:
        return 0.5 - x / 6.0 + x * x / 24.0 - x**3 / 120.0 + x**4 / 720.0 - x**5 / 5040.0
    if x > 700.0:
        return 0.0 if math.isinf(x) else 1.0 / x - 1.0 / (x * x)
    return (x + math.expm1(-x)) / (x * x)


@njit(cache=True, inline="always")
def patch_length(w, i):
    """Wheel ``i``'s patch length [m] as the LuGre models take it (1 m for a lifted wheel)."""
    return w.patch_length[i] if w.fz[i] > 0.0 else 1.0


@njit(cache=True, inline="always")
def commit_slips(w, i, spin):
    """Wheel ``i``'s load [N], patch length [m] (:func:`patch_length`), and lateral and
    longitudinal slip velocities v_ry, v_rx [m/s] at the new spin of :func:`spin_pass`."""
    return w.fz[i], patch_length(w, i), -w.vy[i], spin[0] * w.radius[i] - w.vx[i]


@njit(cache=True, inline="always")
def _spin(w, i, omega, ax, bx):
    """Backward Euler for wheel ``i``'s spin from ``omega`` [rad/s] with the affine
    F_x = F_n (ax + bx v_rx) and the set-valued friction torque |T_f| <= cap: (new spin, held,
    free torque)."""
    dt, inertia, r, fz, cap = w.dt, w.inertia[i], w.radius[i], w.fz[i], w.cap[i]
    stiff = inertia / dt + r * r * fz * bx
    free = inertia / dt * omega + w.drive[i] - r * fz * (ax - bx * w.vx[i])
    held = abs(free) <= cap
    om_new = 0.0 if held else (free - cap * math.copysign(1.0, free)) / stiff
    return om_new, held, free


@njit(cache=True, inline="always")
def _secant(om_est, om_new, prev, have_prev):
    """The next spin estimate (secant step on the fixed point, from the last pass's
    (estimate, residual) ``prev``), and this pass's (estimate, residual) for the next one."""
    res = om_new - om_est
    nxt = om_new
    if have_prev:
        d_est = om_est - prev[0]
        d_res = res - prev[1]
        if abs(d_res) > 1e-12 * (1.0 + abs(om_est)):
            nxt = om_est - res * d_est / d_res
    return nxt, (om_est, res)


@njit(cache=True, inline="always")
def spin_pass(w, i, omega, ax, bx, est, it):
    """One pass ``it`` of the coupled spin solve of wheel ``i`` (``wheel.py``'s scheme), after
    the model's linearisation F_x = F_n (ax + bx v_rx) at the estimate ``est[0]``: the implicit
    update of the spin from ``omega[i]``, and the next estimate (the new spin after the first
    pass, the secant step after the others; the last pass's is not used). ``est`` = (estimate,
    the last pass's (estimate, residual)), ``omega[i]`` for the first pass; returns ((new spin,
    held, free torque), ``est`` for the next pass)."""
    spin = _spin(w, i, omega[i], ax, bx)
    return spin, _secant(est[0], spin[0], est[1], it > 0)


@njit(cache=True, inline="always")
def finish_spin(out, omega, i, spin, cap):
    """Wheel ``i``'s friction torque and held flag into rows 3 and 4 of ``out``, its new spin
    into ``omega``, from the last ``spin`` of :func:`spin_pass` and the capacity ``cap`` [N m]."""
    om_new, held, free = spin
    out[3, i] = free if held else cap * math.copysign(1.0, free)
    out[4, i] = 1.0 if held else 0.0
    omega[i] = om_new
