"""Wheel spin coupled to the tire's bristle states, integrated implicitly (batched).

The spin equation J domega/dt = T_drive - r F_x - T_friction is stiff against the tire: with
J ~ 20 kg m^2, F_n ~ 40 kN and delta1 ~ 1 s/m the bristle damping alone gives a spin time
constant J / (r^2 F_n delta1) ~ 2 ms, and the bristle stiffness a spin-tire oscillation near
50 Hz, so an explicit update at 1/240 s diverges. Each step here is linearly implicit:

1. the tire model freezes its nonlinear coefficients at an estimate of the slip and returns the
   exact affine map F_x = F_n (a + b v_rx) of the step (``TireModel.linearize``);
2. backward Euler for omega with that map is a scalar linear equation per wheel; the brake and
   rolling resistance enter as a set-valued friction torque |T_f| <= T_max opposing the spin,
   solved exactly (the wheel stops and is held if the available torque is not enough to turn it,
   otherwise the full T_max opposes the new spin), so a brake can lock a wheel but never drive
   it backwards;
3. the estimate is refreshed and steps 1-2 repeated ``n_iter`` times (Picard iteration on the
   frozen coefficients, accelerated by a secant step from the third pass on); the tire state
   is then committed with the final slip. Three passes converge the peak force of a brake
   application to within 0.5 % of the fully converged value (see ``docs/tires.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from truckgym.envs.tires.inputs import check_load, check_theta
from truckgym.envs.tires.lugre import TireModel
from truckgym.envs.tires.params import WheelParams
from truckgym.envs.validation import broadcast, finite_array, scalar_in_range

_V_SLIP_MIN = 0.1  # [m/s] floor of the speed in the reported slip ratio only (no physics)


def _as_n(a, n: int) -> np.ndarray:
    """A contiguous float64 array of shape (n,) (no copy when it already is one)."""
    if isinstance(a, np.ndarray) and a.shape == (n,) and a.dtype == np.float64:
        return a if a.flags.c_contiguous else np.ascontiguousarray(a)
    return (
        np.full(n, a, dtype=np.float64)
        if np.ndim(a) == 0
        else np.array(np.broadcast_to(a, (n,)), dtype=np.float64)
    )


@dataclass(frozen=True)
class WheelStep:
    """Result of one coupled step for all wheels (arrays of shape (n,))."""

    fx: np.ndarray  # [N] longitudinal tire force on the vehicle, wheel frame
    fy: np.ndarray  # [N] lateral tire force, wheel frame (positive to the left)
    mz: np.ndarray  # [N m] aligning torque
    omega: np.ndarray  # [rad/s] spin at the end of the step
    slip_ratio: np.ndarray  # [-] (omega r - v_x) / max(|v_x|, 0.1 m/s)
    slip_angle: np.ndarray  # [rad] atan2(v_y, |v_x|)
    friction_torque: np.ndarray  # [N m] brake + rolling resistance torque actually applied
    locked: np.ndarray  # bool: held at omega = 0 by the brake


class WheelSet:
    """``n`` wheels sharing one tire model; call :meth:`step` once per physics step.

    ``model`` is a :class:`truckgym.envs.tires.lugre.TireModel` built for the same ``n``.
    """

    def __init__(
        self, model: TireModel, wheel: WheelParams, n_iter: int = 3, backend: str = "auto"
    ):
        if not isinstance(n_iter, (int, np.integer)) or not 1 <= n_iter <= 10:
            raise ValueError(f"n_iter must be an integer in [1, 10], got {n_iter!r}")
        if backend not in ("auto", "numpy", "numba"):
            raise ValueError(f"backend must be 'auto', 'numpy' or 'numba', got {backend!r}")
        self.model = model
        self.wheel = wheel
        self.n = model.n
        self.n_iter = int(n_iter)
        self.omega = np.zeros(self.n)  # [rad/s]
        # The built-in tire models have compiled kernels of the whole coupled step (_fast.py,
        # _fast_mf.py); the numpy path below is the reference they are tested against.
        kind = _kernel_kind(model)
        if backend == "numba" and kind is None:
            raise ValueError(
                "backend 'numba' needs numba and a built-in tire model (a "
                "DistributedLuGre, LumpedLuGre or MagicFormulaTire)"
            )
        if backend == "numpy":
            kind = None
        #: the compiled step's constant tables (None on the numpy backend)
        self.kernel_tables = model.kernel_tables() if kind is not None else None
        #: which compiled kernel (``_fast.KIND_*``), None on the numpy backend
        self.kernel_kind = kind
        self.backend = "numba" if self.kernel_tables is not None else "numpy"

    def reset(self, omega=0.0) -> None:
        self.omega = np.broadcast_to(finite_array("omega", omega), (self.n,)).astype(float)
        self.model.reset()

    def step(
        self,
        dt: float,
        vx,
        vy,
        fz,
        patch_length,
        drive_torque=0.0,
        brake_torque=0.0,
        theta=1.0,
        radius=None,
        check: bool = True,
        inertia=None,
    ) -> WheelStep:
        """Advance all wheels by ``dt`` [s].

        ``vx``, ``vy`` [m/s]: hub velocity in the wheel frame (forward, left); ``fz`` [N];
        ``patch_length`` [m]; ``drive_torque`` [N m] (signed, forward positive);
        ``brake_torque`` [N m] >= 0, the friction capacity of the brake; ``theta`` adhesion;
        ``radius`` [m] rolling radius (default ``wheel.radius``); ``inertia`` [kg m^2] spin
        inertia per wheel (default ``wheel.spin_inertia``; a driveline adds its reflected
        inertia to the driven wheels). ``check=False`` skips input
        validation in the vehicle's hot loop, where inputs are already known to be valid.
        """
        n = self.n
        if check:
            dt = scalar_in_range("dt", dt, 0.0, 1.0, lo_open=True)
            vx = finite_array("vx", vx)
            vy = finite_array("vy", vy)
            fz, patch_length = check_load(fz, patch_length)
            drive_torque = finite_array("drive_torque", drive_torque)
            brake_torque = finite_array("brake_torque", brake_torque, nonnegative=True)
            theta = check_theta(theta)
            radius = self.wheel.radius if radius is None else finite_array("radius", radius)
            if np.any(np.asarray(radius) <= 0):
                raise ValueError(f"radius must be > 0 (rolling radius, m), got {radius!r}")
            try:
                vx, vy, fz, patch_length, drive_torque, brake_torque, theta, radius = (
                    np.broadcast_to(a, (n,)).astype(float)
                    for a in broadcast(
                        {
                            "vx": vx,
                            "vy": vy,
                            "fz": fz,
                            "patch_length": patch_length,
                            "drive_torque": drive_torque,
                            "brake_torque": brake_torque,
                            "theta": theta,
                            "radius": np.asarray(radius, dtype=float),
                        }
                    )
                )
            except ValueError as exc:
                raise ValueError(f"wheel inputs must broadcast to ({n},): {exc}") from exc
        elif radius is None:
            radius = self.wheel.radius
        r = radius
        if inertia is None:
            inertia = self.wheel.spin_inertia
        elif check:
            inertia = np.broadcast_to(finite_array("inertia", inertia), (n,))
            if np.any(inertia <= 0):
                raise ValueError(f"inertia must be > 0 (spin inertia, kg m^2), got {inertia!r}")
        cap = brake_torque + self.wheel.rolling_resistance * fz * r  # [N m]
        if self.kernel_tables is not None:
            return self._step_fast(
                dt, vx, vy, fz, patch_length, drive_torque, cap, theta, r, inertia
            )
        vry = -vy  # Eq. (9)
        omega_est = self.omega
        prev = None  # (estimate, residual) of the previous iteration, for the secant update
        for it in range(self.n_iter):
            vrx_est = omega_est * r - vx
            lin = self.model.linearize(dt, vrx_est, vry, omega_est * r, fz, patch_length, theta)
            ax, bx = lin.a[0], lin.b[0]
            # J (omega' - omega)/dt = T_d - r F_n (ax + bx (omega' r - vx)) - T_f
            stiff = inertia / dt + r * r * fz * bx
            free = inertia / dt * self.omega + drive_torque - r * fz * (ax - bx * vx)
            held = np.abs(free) <= cap
            omega_new = np.where(held, 0.0, (free - cap * np.sign(free)) / stiff)
            if it == self.n_iter - 1:
                break
            # Secant acceleration of the fixed point omega = Phi(omega): Picard alone converges
            # slowly when the slip jumps (brake applied), because sigma(|v_r|) lags.
            resid = omega_new - omega_est
            if prev is not None:
                d_est = omega_est - prev[0]
                d_res = resid - prev[1]
                ok = np.abs(d_res) > 1e-12 * (1.0 + np.abs(omega_est))
                step = np.where(ok, resid * d_est / np.where(ok, d_res, 1.0), 0.0)
                omega_next = np.where(ok, omega_est - step, omega_new)
            else:
                omega_next = omega_new
            prev = (omega_est, resid)
            omega_est = omega_next
        vrx = omega_new * r - vx
        fx, fy, mz = self.model.commit(lin, vrx, vry)
        self.omega = omega_new
        friction = np.where(held, free, cap * np.sign(free))
        speed = np.maximum(np.abs(vx), _V_SLIP_MIN)
        return WheelStep(
            fx=fx,
            fy=fy,
            mz=mz,
            omega=omega_new,
            slip_ratio=vrx / speed,
            slip_angle=np.arctan2(vy, np.abs(vx)),
            friction_torque=friction,
            locked=held & (cap > 0.0),
        )

    def step_compiled(self, dt, vx, vy, fz, patch_length, drive, brake, theta, radius, inertia):
        """The vehicle's hot path: the compiled kernel on (n,) float64 contiguous arrays, no
        checks and no :class:`WheelStep`; returns rows fx, fy, mz, friction torque, held
        (5, n). Only for the numba backend."""
        cap = brake + self.wheel.rolling_resistance * fz * radius  # [N m]
        out = np.empty((5, self.n))
        self._kernel(dt, vx, vy, fz, patch_length, drive, cap, theta, radius, inertia, out)
        return out

    def _kernel(self, dt, vx, vy, fz, patch_length, drive, cap, theta, r, inertia, out):
        from truckgym.envs.tires import _fast

        kind = self.kernel_kind
        w = _fast.WheelInputs(
            float(dt), vx, vy, fz, patch_length, drive, cap, theta, r, inertia, self.n_iter
        )
        if kind == _fast.KIND_DISTRIBUTED:
            _fast.distributed_wheel_step(w, self.omega, self.model.z, self.kernel_tables, out)
        elif kind == _fast.KIND_LUMPED:
            _fast.lumped_wheel_step(w, self.omega, self.model.z, self.kernel_tables, out)
        else:
            from truckgym.envs.tires._fast_mf import mf_wheel_step

            mf_wheel_step(w, self.omega, self.kernel_tables, out)

    def _step_fast(self, dt, vx, vy, fz, patch_length, drive, cap, theta, r, inertia):
        n = self.n
        out = np.empty((5, n))
        vx, vy, fz, patch_length, drive, cap, theta, r, inertia = (
            _as_n(a, n) for a in (vx, vy, fz, patch_length, drive, cap, theta, r, inertia)
        )
        self._kernel(float(dt), vx, vy, fz, patch_length, drive, cap, theta, r, inertia, out)
        held = out[4] > 0.5
        omega = self.omega.copy()
        vrx = omega * r - vx
        speed = np.maximum(np.abs(vx), _V_SLIP_MIN)
        return WheelStep(
            fx=out[0],
            fy=out[1],
            mz=out[2],
            omega=omega,
            slip_ratio=vrx / speed,
            slip_angle=np.arctan2(vy, np.abs(vx)),
            friction_torque=out[3],
            locked=held & (cap > 0.0),
        )


def _kernel_kind(model: TireModel) -> int | None:
    """The compiled kernel of a built-in tire model (``_fast.KIND_*``), or None."""
    from truckgym.envs.tires import _fast
    from truckgym.envs.tires.lugre import DistributedLuGre, LumpedLuGre
    from truckgym.envs.tires.magic_formula import MagicFormulaTire

    if not _fast.AVAILABLE:
        return None
    for cls, kind in (
        (DistributedLuGre, _fast.KIND_DISTRIBUTED),
        (LumpedLuGre, _fast.KIND_LUMPED),
        (MagicFormulaTire, _fast.KIND_MAGIC_FORMULA),
    ):
        if isinstance(model, cls):
            return kind
    return None
