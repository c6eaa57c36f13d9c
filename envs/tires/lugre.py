"""Dynamic LuGre tire models, batched over tires.

- :class:`DistributedLuGre` -- the bristle PDE of the seed's Eq. (8) on a grid along the patch,
  forces by Eqs. (11)-(12);
- :class:`LumpedLuGre` -- the patch-averaged model (Canudas-de-Wit et al. 2003) with the
  load-distribution factor chosen so that its steady state equals the distributed one;
- :class:`LuGreFriction` -- the point friction element of Eqs. (1)-(3) (Stribeck, hysteresis).

Each tire model exposes the same two-stage step used by :class:`truckgym.envs.tires.WheelSet`:
``linearize`` freezes the nonlinear coefficients at an estimate of the slip velocities and
returns the exact affine dependence of the new bristle states, and hence of the forces, on the
slip velocity of the step, ``F_i / F_n = a_i + b_i v_ri``; ``commit`` applies the final slip
velocities and advances the state. ``step`` does both for prescribed kinematics.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from truckgym.envs.tires._math import (
    SERIES_COEF,
    MzMoment,
    bernoulli_b,
    fitted_weight,
    lever_integral,
    moments,
    phi1,
    phi2,
    stribeck,
    trapezoid_pieces,
)
from truckgym.envs.tires.inputs import kinematic_inputs
from truckgym.envs.tires.params import LuGreParams
from truckgym.envs.tires.steady import slip_parameters
from truckgym.envs.validation import scalar_in_range


@dataclass
class Linearization:
    """Affine force model for one step: F_i / F_n = a[i] + b[i] * v_ri, i = x, y (arrays (2, n))."""

    a: np.ndarray
    b: np.ndarray
    fz: np.ndarray  # [N]
    patch_length: np.ndarray  # [m]
    direction: np.ndarray  # +1 rolling forwards, -1 backwards (leading edge for M_z)
    dt: float  # [s]
    extra: dict


class TireModel:
    """Common driver of the two-stage step; subclasses implement linearize/commit/reset."""

    n: int

    def step(self, dt, v, omega_r, slip_angle, fz, patch_length, theta=1.0):
        """Advance by ``dt`` [s] with prescribed kinematics (see ``steady_state_forces`` for the
        arguments); returns (F_x, F_y, M_z) [N, N, N m] at the end of the step."""
        dt = scalar_in_range("dt", dt, 0.0, 1.0, lo_open=True)
        vrx, vry, omega_r, fz, pl, th = kinematic_inputs(
            v, omega_r, slip_angle, fz, patch_length, theta
        )
        if vrx.shape != (self.n,):
            vrx, vry, omega_r, fz, pl, th = (
                np.broadcast_to(a, (self.n,)) for a in (vrx, vry, omega_r, fz, pl, th)
            )
        lin = self.linearize(dt, vrx, vry, omega_r, fz, pl, th)
        return self.commit(lin, vrx, vry)

    def forces(self, lin: Linearization, vrx, vry) -> tuple[np.ndarray, np.ndarray]:
        return lin.fz * (lin.a[0] + lin.b[0] * vrx), lin.fz * (lin.a[1] + lin.b[1] * vry)


def _check_n_tires(n_tires) -> int:
    if not isinstance(n_tires, (int, np.integer)) or n_tires < 1:
        raise ValueError(f"n_tires must be an integer >= 1, got {n_tires!r}")
    return int(n_tires)


class _LuGreModel(TireModel):
    """What the distributed and lumped models share: parameters, bristle state, reset."""

    def __init__(self, params: LuGreParams, n_tires: int, state_shape: tuple[int, ...]):
        self.params = params
        self.n = _check_n_tires(n_tires)
        self.z = np.zeros((2, self.n, *state_shape))  # [m] bristle deflection, x and y
        self._q0 = float(lever_integral(params.zeta_l, params.zeta_r, 0.0, 1.0))
        self._d0 = params.delta0[:, None]
        self._d1 = params.delta1[:, None]
        self._d2 = params.delta2[:, None]

    def friction_tables(self):
        """The friction and bristle constants of the compiled wheel steps
        (:class:`truckgym.envs.tires._fast_wheel.LuGreTables`)."""
        from truckgym.envs.tires._fast_wheel import LuGreTables

        p = self.params
        return LuGreTables(
            p.mu_c, p.mu_s, float(p.v_s), float(p.alpha_s), p.delta0, p.delta1, p.delta2
        )

    def reset(self, mask=None) -> None:
        """Relax the bristles of all tires, or of those where ``mask`` is true."""
        if mask is None:
            self.z[...] = 0.0
        else:
            self.z[:, np.asarray(mask, dtype=bool)] = 0.0


def _common(params: LuGreParams, vrx, vry, omega_r, fz, patch_length, theta):
    w = np.abs(omega_r)  # [m/s] speed at which bristles cross the patch, Eq. (6)
    pl = np.where(fz > 0.0, patch_length, 1.0)
    u, tg, y = slip_parameters(params, vrx, vry, w, pl, theta)
    with np.errstate(divide="ignore", invalid="ignore"):
        sigma = np.where(u > 0.0, params.delta0[:, None] * u / tg, 0.0)  # [1/s], Eq. (8)
    direction = np.where(omega_r < 0.0, -1.0, 1.0)
    return w, pl, y, sigma, direction


class DistributedLuGre(_LuGreModel):
    """Distributed LuGre tire (seed Eqs. 8, 11, 12) for ``n_tires`` tires.

    Discretisation (``docs/tires.md``): nodes at zeta_j = j L / N, j = 1..N, with the inflow
    condition z(0) = 0. The transport term uses an exponentially fitted upwind difference whose
    coefficient lambda = sigma / (exp(sigma dzeta / w) - 1) makes the discrete steady state equal
    the exact profile of Eq. (13) at the nodes for any N; time integration is backward Euler
    with sigma frozen over the step, so the update is unconditionally stable and affine in the
    slip velocity. F_x, F_y use the matching exponentially fitted quadrature (exact for the
    steady profile); M_z integrates against the exact cell integrals of the trapezoidal
    pressure times the lever arm, second order in 1/N.
    """

    def __init__(self, params: LuGreParams, n_tires: int, n_elements: int = 16):
        if not isinstance(n_elements, (int, np.integer)) or not 2 <= n_elements <= 1000:
            raise ValueError(f"n_elements must be an integer in [2, 1000], got {n_elements!r}")
        super().__init__(params, n_tires, (int(n_elements),))
        self.n_elements = N = int(n_elements)
        j = np.arange(N)
        self._lower = j[:, None] - j[None, :]  # j - k
        self._mask = self._lower >= 0
        self._lower = np.where(self._mask, self._lower, 0)
        self._cell_lever, self._mz_cols, self._mz_coef = _mz_cell_tables(
            params.zeta_l, params.zeta_r, N
        )

    def kernel_tables(self):
        """The constant arrays of the compiled wheel step
        (:class:`truckgym.envs.tires._fast.DistributedTables`)."""
        from truckgym.envs.tires._fast import DistributedTables

        xi, k = self._mz_cols
        return DistributedTables(
            self.friction_tables(),
            np.ascontiguousarray(self._cell_lever),
            np.ascontiguousarray(xi, dtype=np.float64),
            np.ascontiguousarray(k, dtype=np.int64),
            np.ascontiguousarray(self._mz_coef),
            float(self._q0),
            np.ascontiguousarray(SERIES_COEF),
        )

    def linearize(self, dt, vrx, vry, omega_r, fz, patch_length, theta) -> Linearization:
        N = self.n_elements
        w, pl, y, sigma, direction = _common(
            self.params, vrx, vry, omega_r, fz, patch_length, theta
        )
        x = y / N  # sigma * dzeta / w: decay over one cell of the steady profile
        dzeta = pl / N  # [m]
        lam = w / dzeta * bernoulli_b(x)  # [1/s] fitted transport coefficient
        p = 1.0 / (1.0 + dt * sigma + dt * lam)
        c = dt * lam * p  # weight of the upstream node in the backward-Euler sweep
        powers = c[..., None] ** np.arange(N)  # (2, n, N)
        sweep = powers[..., self._lower] * self._mask  # (2, n, N, N) lower-triangular Toeplitz
        z_old = self.z
        a_nodes = p[..., None] * np.einsum("...jk,...k->...j", sweep, z_old)
        b_nodes = (p * dt)[..., None] * np.cumsum(powers, axis=-1)  # d z_new / d v_r
        # exponentially fitted quadrature of the uniform pressure: node weights 1/N except the
        # trailing node, which carries (1 - w_a)/N; the inflow node z(0) = 0 carries nothing.
        wa = fitted_weight(x)
        weights = np.full(z_old.shape, 1.0 / N)
        weights[..., -1] = (1.0 - wa) / N
        k_new = self._d0 + self._d1 / dt
        a = k_new * np.sum(weights * a_nodes, axis=-1) - self._d1 / dt * np.sum(
            weights * z_old, axis=-1
        )
        b = k_new * np.sum(weights * b_nodes, axis=-1) + self._d2
        mz_weights = self._mz_node_weights(x[1])
        extra = {"a_nodes": a_nodes, "b_nodes": b_nodes, "mz_weights": mz_weights}
        return Linearization(a, b, fz, pl, direction, dt, extra)

    def _mz_node_weights(self, x):
        """Node weights of int w(t)(1/2 - t) z(t) dt with z exponential inside each cell.

        Inside a cell z = A + B exp(-x s) (s in [0, 1] across the cell) through both node
        values, the shape of the steady profile; the integral is then a combination of the
        moments R_k(x, s) / (1 - exp(-x)) at the cell end and at trapezoid kinks, precomputed
        per cell as ``_mz_coef``. Exact for the steady state; linear interpolation as x -> 0.
        """
        xi, k = self._mz_cols
        r, r_over_x = moments(x, xi, k)  # (n, K)
        denom = np.where(x >= 1.0, -np.expm1(-np.minimum(x, 745.0)), 1.0)[:, None]
        hat = np.where(x[:, None] >= 1.0, r / denom, r_over_x / phi1(np.minimum(x, 1.0))[:, None])
        right = hat @ self._mz_coef.T  # (n, N): int over cell i of f psi, psi the exp. hat
        left = self._cell_lever[None, :] - right  # int of f (1 - psi)
        weights = right.copy()
        weights[:, :-1] += left[:, 1:]  # node j is the left end of cell j + 1
        return weights

    def commit(self, lin: Linearization, vrx, vry):
        p = self.params
        vr = np.stack([vrx, vry])
        z_new = lin.extra["a_nodes"] + lin.extra["b_nodes"] * vr[..., None]
        fx, fy = self.forces(lin, vrx, vry)
        zy_rate = (z_new[1] - self.z[1]) / lin.dt  # [m/s] dz_y/dt at the nodes
        mw = lin.extra["mz_weights"]
        bristle = np.sum(mw * (p.delta0_y * z_new[1] + p.delta1_y * zy_rate), axis=-1)
        mz = lin.fz * lin.patch_length * lin.direction * (bristle + p.delta2_y * vry * self._q0)
        # A wheel off the road has no patch: its bristles relax.
        self.z = np.where(lin.fz[None, :, None] > 0.0, z_new, 0.0)
        return fx, fy, mz


def _mz_cell_tables(zeta_l: float, zeta_r: float, n_cells: int):
    """Per-cell tables for :meth:`DistributedLuGre._mz_node_weights`.

    Returns the exact cell integrals of f(t) = w(t)(1/2 - t), the moment columns (xi, k) that
    are needed, and a matrix C with int_cell f psi = sum_col C[cell, col] R_k(x, xi)/(1 - e^-x).
    """
    h = 1.0 / n_cells
    edges = np.arange(n_cells + 1) * h
    cells = lever_integral(zeta_l, zeta_r, edges[:-1], edges[1:])
    cols: dict[tuple[float, int], int] = {}
    entries: list[tuple[int, int, float]] = []
    for i in range(n_cells):
        t0 = edges[i]
        for a, b, (c0, c1, c2) in trapezoid_pieces(zeta_l, zeta_r):
            lo, hi = max(a, t0), min(b, t0 + h)
            if hi <= lo:
                continue
            # f in the local coordinate s = (t - t0) / h: d0 + d1 s + d2 s^2
            d = (c0 + c1 * t0 + c2 * t0 * t0, (c1 + 2.0 * c2 * t0) * h, c2 * h * h)
            s_lo, s_hi = (lo - t0) / h, (hi - t0) / h
            for k, dk in enumerate(d):
                if dk == 0.0:
                    continue
                for s_end, sign in ((s_hi, 1.0), (s_lo, -1.0)):
                    if s_end <= 0.0:
                        continue
                    key = (round(s_end, 12), k)
                    col = cols.setdefault(key, len(cols))
                    entries.append((i, col, sign * dk * h))
    coef = np.zeros((n_cells, len(cols)))
    for i, col, v in entries:
        coef[i, col] += v
    xi = np.array([key[0] for key in cols])
    k = np.array([key[1] for key in cols])
    return cells, (xi, k), coef


class LumpedLuGre(_LuGreModel):
    """Lumped (patch-averaged) LuGre tire, one mean deflection per direction and tire.

    dz/dt = v_r - (sigma + kappa |omega r|) z with kappa chosen so that the steady state equals
    the distributed model's exactly for uniform pressure (kappa runs from 2/L at zero slip to
    1/L in full sliding; Canudas-de-Wit et al. 2003 discuss this kappa). M_z uses the steady
    ratio of the aligning moment to the mean bristle force (pneumatic trail of the bristles).
    """

    def __init__(self, params: LuGreParams, n_tires: int):
        super().__init__(params, n_tires, ())
        self._mz_moment = MzMoment(params.zeta_l, params.zeta_r)

    def kernel_tables(self):
        """The constants of the compiled wheel step
        (:class:`truckgym.envs.tires._fast_lumped.LumpedTables`)."""
        from truckgym.envs.tires._fast_lumped import LumpedTables

        xi, n, g = self._mz_moment.terms()
        return LumpedTables(
            self.friction_tables(), xi, n, g, float(self._q0), np.ascontiguousarray(SERIES_COEF)
        )

    def linearize(self, dt, vrx, vry, omega_r, fz, patch_length, theta) -> Linearization:
        w, pl, y, sigma, direction = _common(
            self.params, vrx, vry, omega_r, fz, patch_length, theta
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            sigma_eff = np.where(w > 0.0, (w / pl) / phi2(y), sigma)  # sigma + kappa w [1/s]
        decay = np.exp(-sigma_eff * dt)
        b_z = dt * phi1(sigma_eff * dt)
        a_z = self.z * decay
        k_new = self._d0 + self._d1 / dt
        a = k_new * a_z - self._d1 / dt * self.z
        b = k_new * b_z + self._d2
        q, q_over_y = self._mz_moment(y[1])
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(y[1] >= 1.0, q / (1.0 - phi1(y[1])), q_over_y / phi2(y[1]))
        return Linearization(a, b, fz, pl, direction, dt, {"a_z": a_z, "b_z": b_z, "ratio": ratio})

    def commit(self, lin: Linearization, vrx, vry):
        p = self.params
        vr = np.stack([vrx, vry])
        z_new = lin.extra["a_z"] + lin.extra["b_z"] * vr
        fx, fy = self.forces(lin, vrx, vry)
        bristle = lin.extra["ratio"] * (
            p.delta0_y * z_new[1] + p.delta1_y * (z_new[1] - self.z[1]) / lin.dt
        )
        mz = lin.fz * lin.patch_length * lin.direction * (bristle + p.delta2_y * vry * self._q0)
        self.z = np.where(lin.fz[None, :] > 0.0, z_new, 0.0)
        return fx, fy, mz


class LuGreFriction:
    """Point LuGre friction element, seed Eqs. (1)-(3), normalised by the normal load.

    ``step`` integrates dz/dt = v - sigma(v) z exactly for a velocity held constant over the
    step (so it is stable for any dt) and returns F / F_n = delta0 z + delta1 dz/dt + delta2 v.
    """

    def __init__(self, params: LuGreParams, direction: str = "x"):
        if direction not in ("x", "y"):
            raise ValueError(f"direction must be 'x' or 'y', got {direction!r}")
        i = 0 if direction == "x" else 1
        self.mu_c, self.mu_s = params.mu_c[i], params.mu_s[i]
        self.v_s, self.alpha_s = params.v_s, params.alpha_s
        self.d0, self.d1, self.d2 = params.delta0[i], params.delta1[i], params.delta2[i]
        self.z = 0.0

    def steady(self, v):
        """Steady friction (the Stribeck curve of seed Fig. 12): g(v) sgn(v) + delta2 v."""
        v = np.asarray(v, dtype=float)
        return np.sign(v) * stribeck(self.mu_c, self.mu_s, self.v_s, self.alpha_s, v) + self.d2 * v

    def step(self, dt: float, v: float) -> float:
        g = float(stribeck(self.mu_c, self.mu_s, self.v_s, self.alpha_s, v))
        sigma = self.d0 * abs(v) / g  # Eq. (2)
        z_new = self.z * np.exp(-sigma * dt) + v * dt * float(phi1(sigma * dt))
        rate = (z_new - self.z) / dt
        self.z = z_new
        return self.d0 * z_new + self.d1 * rate + self.d2 * v  # Eq. (1)

    def simulate(self, v, dt: float) -> np.ndarray:
        """Friction F / F_n along a velocity history ``v`` [m/s] sampled every ``dt`` [s]."""
        return np.array([self.step(dt, float(vi)) for vi in np.asarray(v, dtype=float)])
