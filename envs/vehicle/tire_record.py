"""The record of one physics step at the tires (:class:`TireRecord`), what every contact
backend of ``contact.py`` returns, with the input check and the quaternion rotation they share."""

from __future__ import annotations

import math

import numpy as np

from truckgym.envs.vehicle import _record


def rotation_matrix(q) -> np.ndarray:
    """Rotation matrix of a PyBullet quaternion (x, y, z, w), without a client round trip."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _row(k: int, doc: str) -> property:
    return property(lambda self: self.record[k], doc=doc)


class TireRecord:
    """What one physics step produced at the tires: a read-only record (``_record.N_RECORD``,
    n) over the wheels (order of ``VehicleConfig.wheels``), one row per quantity, read
    through the properties below. One record array per step and views into it: a step costs
    no per-field copies."""

    __slots__ = ("drive_torque", "record", "time")

    def __init__(self, time: float, record: np.ndarray, drive_torque: np.ndarray):
        self.time = time  # [s]
        record.setflags(write=False)  # (half the cost of record.flags.writeable = False)
        self.record = record
        self.drive_torque = drive_torque  # [N m] applied to each wheel (driveline, signed)

    fx = _row(_record.R_FX, "[N] longitudinal tire force, wheel frame")
    fy = _row(_record.R_FY, "[N] lateral tire force")
    fz = _row(_record.R_FZ, "[N] normal load")
    mz = _row(_record.R_MZ, "[N m] aligning torque")
    omega = _row(_record.R_OMEGA, "[rad/s] wheel spin")
    slip_ratio = _row(_record.R_SLIP, "[-] (omega r - v_x) / max(|v_x|, 0.1 m/s)")
    slip_angle = _row(_record.R_ALPHA, "[rad] atan2(v_y, |v_x|)")
    friction_torque = _row(_record.R_FRICTION, "[N m] brake + rolling resistance torque applied")
    theta = _row(_record.R_THETA, "[-] adhesion under each wheel")
    vx = _row(_record.R_VX, "[m/s] hub velocity along the wheel heading (road plane)")
    vy = _row(_record.R_VY, "[m/s] hub velocity to the left (road plane)")

    @property
    def contact(self) -> np.ndarray:
        """(n, 3) [m] contact points, world."""
        return self.record[_record.R_CX : _record.R_CZ + 1].T

    @property
    def locked(self) -> np.ndarray:
        """Wheels held still by their brakes this step."""
        return self.record[_record.R_HELD] > 0.5


def check_torques(drive: np.ndarray, brake: np.ndarray) -> None:
    """Raise ValueError unless the drive torques are finite and the brake capacities finite and
    non-negative [N m]."""
    if not (math.isfinite(drive.sum()) and math.isfinite(brake.sum())):
        raise ValueError("drive_torque and brake_torque must be finite")
    if brake.min() < 0:
        raise ValueError(f"brake_torque must be >= 0 (a friction capacity), got {brake}")


__all__ = ["TireRecord", "check_torques", "rotation_matrix"]
