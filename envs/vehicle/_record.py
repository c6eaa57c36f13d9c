"""The records of one vehicle step (numba): the rows of the per-wheel tire record the fused step
fills, where ``Truck.state()`` keeps what, and the vehicle's body record kernel.

:func:`vehicle_record` reduces the multibody's state after a step and the step's tire record
to the numbers of ``VehicleState`` (position, attitude, speed, accelerations, seat motion,
load transfer) and accounts the brakes' heat, in one compiled call from Python.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from truckgym.envs.vehicle._contact import quat_rotation

#: rows of the per-wheel record the fused step (``_step.tire_step``) fills
(
    R_FX,
    R_FY,
    R_FZ,
    R_MZ,
    R_OMEGA,
    R_SLIP,
    R_ALPHA,
    R_FRICTION,
    R_THETA,
    R_VX,
    R_VY,
    R_CX,
    R_CY,
    R_CZ,
    R_HELD,
) = range(15)
N_RECORD = 15
#: where the wheel carriers start in ``Truck.state()`` (after the chassis' 13 values)
S_CARRIERS = 13

#: entries of :func:`chassis_record`'s output vector; the axles' LTRs follow from C_LTR_AXLE
(
    C_X,
    C_Y,
    C_Z,
    C_ROLL,
    C_PITCH,
    C_YAW,
    C_SPEED,
    C_AX,
    C_AY,
    C_YAW_RATE,
    C_SIDESLIP,
    C_SEAT_X,
    C_SEAT_Y,
    C_SEAT_Z,
    C_LTR,
    C_LTR_AXLE,
) = range(16)


def n_chassis(n_axles: int) -> int:
    """Length of :func:`chassis_record`'s output for ``n_axles`` axles (two wheels each)."""
    return C_LTR_AXLE + n_axles


@njit(cache=True)
def brake_heat(brake, friction, omega, fz, rr_r0, dt, heat, power):
    """The drums' heat flow ``power`` [W] and its integral ``heat`` [J] (accumulates
    ``power dt``): of the friction torque ``friction`` [N m] the wheel integrator applied
    (brake capacity ``brake`` [N m] plus rolling resistance ``rr_r0`` f_r r0 F_z, with the
    wheel loads ``fz`` [N]), the brake's share times the spin ``omega`` [rad/s]."""
    for i in range(fz.shape[0]):
        cap = brake[i] + rr_r0 * fz[i]
        share = brake[i] / cap if cap > 0.0 else 0.0
        power[i] = abs(friction[i] * omega[i]) * share
        heat[i] += power[i] * dt


@njit(cache=True)
def chassis_record(b, cab, com_offset, seat_local, prev, dt, fz, out):
    """The vehicle's per-step body record from the chassis and cab states.

    ``b``, ``cab`` (13,): chassis and cab CG position [m], quaternion, velocity [m/s],
    angular velocity [rad/s] (world), as ``Truck.state``. ``prev`` (7,): a flag (1 when it holds
    the last step's velocities), the chassis CG and seat velocities [m/s] of the last step;
    updated in place. ``fz`` (n,) [N] wheel loads, left and right of each axle in turn. Fills
    ``out`` (``n_chassis(n // 2)``,): see the C_ indices; accelerations are finite differences
    of the velocities over ``dt`` (seat: in cab axes, without gravity, as ISO 2631 wants the
    accelerometer's motion).
    """
    r = np.empty((3, 3))
    rc = np.empty((3, 3))
    quat_rotation(b, 3, r)
    quat_rotation(cab, 3, rc)
    for k in range(3):  # chassis reference point = CG - R c
        out[C_X + k] = b[k] - (
            r[k, 0] * com_offset[0] + r[k, 1] * com_offset[1] + r[k, 2] * com_offset[2]
        )
    qx, qy, qz, qw = b[3], b[4], b[5], b[6]
    out[C_ROLL] = np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    out[C_PITCH] = -np.arcsin(max(-1.0, min(1.0, 2 * (qw * qy - qz * qx))))  # nose up > 0
    out[C_YAW] = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    vx, vy, vz = b[7], b[8], b[9]
    u = r[0, 0] * vx + r[1, 0] * vy + r[2, 0] * vz  # [m/s] chassis axes
    v = r[0, 1] * vx + r[1, 1] * vy + r[2, 1] * vz
    out[C_SPEED] = u
    out[C_YAW_RATE] = r[0, 2] * b[10] + r[1, 2] * b[11] + r[2, 2] * b[12]
    out[C_SIDESLIP] = np.arctan2(v, max(abs(u), 0.1))
    arm = np.empty(3)
    for k in range(3):
        arm[k] = rc[k, 0] * seat_local[0] + rc[k, 1] * seat_local[1] + rc[k, 2] * seat_local[2]
    wx, wy, wz = cab[10], cab[11], cab[12]
    sx = cab[7] + wy * arm[2] - wz * arm[1]  # [m/s] seat: v + omega x arm
    sy = cab[8] + wz * arm[0] - wx * arm[2]
    sz = cab[9] + wx * arm[1] - wy * arm[0]
    if prev[0] > 0.0:
        dvx, dvy, dvz = (vx - prev[1]) / dt, (vy - prev[2]) / dt, (vz - prev[3]) / dt
        out[C_AX] = r[0, 0] * dvx + r[1, 0] * dvy + r[2, 0] * dvz
        out[C_AY] = r[0, 1] * dvx + r[1, 1] * dvy + r[2, 1] * dvz
        dsx, dsy, dsz = (sx - prev[4]) / dt, (sy - prev[5]) / dt, (sz - prev[6]) / dt
        for k in range(3):
            out[C_SEAT_X + k] = rc[0, k] * dsx + rc[1, k] * dsy + rc[2, k] * dsz
    else:
        out[C_AX] = 0.0
        out[C_AY] = 0.0
        out[C_SEAT_X] = out[C_SEAT_Y] = out[C_SEAT_Z] = 0.0
    prev[0] = 1.0
    prev[1], prev[2], prev[3] = vx, vy, vz
    prev[4], prev[5], prev[6] = sx, sy, sz
    # (right - left) / (right + left), as truckgym.envs.metrics.safety (0 for a lifted axle)
    sl = 0.0
    sr = 0.0
    for a in range(fz.shape[0] // 2):
        left, right = fz[2 * a], fz[2 * a + 1]
        sl += left
        sr += right
        out[C_LTR_AXLE + a] = (right - left) / (right + left) if right + left > 0.0 else 0.0
    out[C_LTR] = (sr - sl) / (sr + sl) if sr + sl > 0.0 else 0.0


#: the vehicle record's memory (:func:`vehicle_record`): where each part starts
(M_COM, M_SEAT, M_PREV, M_DT, M_RR, M_HEAT) = (0, 3, 6, 13, 14, 15)


@njit(cache=True)
def vehicle_record(flat, s_cab, rec, brake, mem, power, out):
    """:func:`brake_heat` and :func:`chassis_record` from ``Truck.state()`` (``flat``, the cab
    from ``s_cab``), the step's tire record ``rec`` (N_RECORD, n) and one memory vector ``mem``:
    the CG offset (3) [m], seat point in the cab (3) [m], ``prev`` (7), dt [s], f_r r0 [m], the
    heat (n) [J] (the M_ offsets). Seven arguments instead of fourteen: each array argument
    costs its unboxing on every call from Python."""
    n = rec.shape[1]
    dt = mem[M_DT]
    brake_heat(
        brake,
        rec[R_FRICTION],
        rec[R_OMEGA],
        rec[R_FZ],
        mem[M_RR],
        dt,
        mem[M_HEAT : M_HEAT + n],
        power,
    )
    chassis_record(
        flat[:S_CARRIERS],
        flat[s_cab : s_cab + 13],
        mem[M_COM : M_COM + 3],
        mem[M_SEAT : M_SEAT + 3],
        mem[M_PREV : M_PREV + 7],
        dt,
        rec[R_FZ],
        out,
    )
