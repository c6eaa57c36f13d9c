"""Vehicle-dynamics quantities of the safety metrics, as pure functions of the tire and body
signals: load transfer, slips, lateral acceleration, lateral offset (conventions:
:mod:`truckgym.envs.metrics.safety`)."""

from __future__ import annotations

import numpy as np

from truckgym.envs.validation import broadcast, finite_array

__all__ = [
    "AXLES",
    "WHEELS",
    "axle_load_transfer",
    "lateral_acceleration",
    "lateral_offset",
    "load_transfer_ratio",
    "longitudinal_slip",
    "sideslip_angle",
    "slip_angle",
    "vehicle_load_transfer",
]

WHEELS: tuple[str, ...] = (
    "front_left",
    "front_right",
    "middle_left",
    "middle_right",
    "rear_left",
    "rear_right",
)
AXLES: tuple[str, ...] = ("front", "middle", "rear")


# ----------------------------------------------------------------------------------------------
# Pure functions
# ----------------------------------------------------------------------------------------------


def load_transfer_ratio(fz_left, fz_right) -> np.ndarray:
    """(Fz_right - Fz_left) / (Fz_right + Fz_left) for normal loads [N] >= 0; 0 where both are 0."""
    left = finite_array("fz_left", fz_left, nonnegative=True)
    right = finite_array("fz_right", fz_right, nonnegative=True)
    left, right = broadcast({"fz_left": left, "fz_right": right})
    total = left + right
    # An unloaded pair has no side that carries more: 0, not 0/0.
    return np.divide(right - left, total, out=np.zeros_like(total), where=total > 0.0)


def _wheel_loads(fz) -> np.ndarray:
    fz = finite_array("fz", fz, nonnegative=True)
    if fz.ndim == 0 or fz.shape[-1] < 2 or fz.shape[-1] % 2:
        raise ValueError(
            f"fz must have an even number >= 2 of wheels on its last axis "
            f"(left, right per axle, front to rear), got shape {fz.shape}"
        )
    return fz


def axle_load_transfer(fz) -> np.ndarray:
    """LTR of each axle from wheel loads ``fz`` [N], shape (..., 2 n_axles) -> (..., n_axles)."""
    fz = _wheel_loads(fz)
    return load_transfer_ratio(fz[..., 0::2], fz[..., 1::2])


def vehicle_load_transfer(fz) -> np.ndarray:
    """Whole-vehicle LTR: sum of right-wheel loads against sum of left-wheel loads."""
    fz = _wheel_loads(fz)
    return load_transfer_ratio(fz[..., 0::2].sum(axis=-1), fz[..., 1::2].sum(axis=-1))


def slip_angle(vx, vy) -> np.ndarray:
    """Wheel slip angle atan2(v_y, v_x) [rad] from the hub velocity in wheel axes [m/s]."""
    vx, vy = broadcast({"vx": finite_array("vx", vx), "vy": finite_array("vy", vy)})
    return np.arctan2(vy, vx)


def sideslip_angle(vx, vy) -> np.ndarray:
    """Vehicle sideslip beta = atan2(v_y, v_x) [rad] from the body velocity at the CG [m/s]."""
    return slip_angle(vx, vy)


def longitudinal_slip(vx, omega_r) -> np.ndarray:
    """Longitudinal slip (omega r - v_x) / max(|omega r|, |v_x|) [-]: in [-1, 1] whenever the
    wheel turns the way the hub moves, |kappa| <= 2 in general (a wheel spun backwards).

    ``vx`` is the hub velocity along the wheel heading [m/s], ``omega_r`` the circumferential
    speed omega times the rolling radius [m/s]. 0 at rest.
    """
    vx, wr = broadcast({"vx": finite_array("vx", vx), "omega_r": finite_array("omega_r", omega_r)})
    den = np.maximum(np.abs(wr), np.abs(vx))
    return np.divide(wr - vx, den, out=np.zeros_like(den), where=den > 0.0)


def lateral_acceleration(vx, yaw_rate, vy_dot=0.0) -> np.ndarray:
    """Lateral acceleration in body axes a_y = dv_y/dt + v_x r [m/s^2] (v_x [m/s], r [rad/s],
    dv_y/dt [m/s^2]); in a steady turn of radius R it is v^2 / R."""
    vx, r, vyd = broadcast(
        {
            "vx": finite_array("vx", vx),
            "yaw_rate": finite_array("yaw_rate", yaw_rate),
            "vy_dot": finite_array("vy_dot", vy_dot),
        }
    )
    return vyd + vx * r


def lateral_offset(x, y, centre_x, centre_y, heading) -> np.ndarray:
    """Signed distance [m] of the point (x, y) from the lane centre line, > 0 to the left.

    (centre_x, centre_y) [m] is the centre-line point nearest the vehicle and ``heading`` [rad]
    the centre line's direction there (both from the road model).
    """
    x, y, cx, cy, h = broadcast(
        {
            "x": finite_array("x", x),
            "y": finite_array("y", y),
            "centre_x": finite_array("centre_x", centre_x),
            "centre_y": finite_array("centre_y", centre_y),
            "heading": finite_array("heading", heading),
        }
    )
    return -(x - cx) * np.sin(h) + (y - cy) * np.cos(h)
