"""One compiled call per physics step for the truck's tires and suspension (numba).

The truck's per-step numerics (``truck.py`` documents the models) are small loops over six
wheels; run as a chain of separate numpy or numba calls, their dispatch and the array
conversions between them cost more than the arithmetic. :func:`tire_step` does the whole chain
in one call, from the states PyBullet returns to the forces it is given:

1. road samples under each patch (``_contact.envelope_points``), the road's compiled contact
   query (:func:`truckgym.envs.roads._fast.contact_kernel`) or the analytic plane, their patch
   average (``_contact.envelope_average``);
2. contact geometry, normal load, patch length, rolling radius (``_contact.wheel_contact``);
3. the coupled wheel-spin and tire step of the vehicle's tire model, brake and rolling
   resistance as one friction capacity: :func:`truckgym.envs.tires._fast.distributed_wheel_step`
   (distributed LuGre), :func:`~truckgym.envs.tires._fast.lumped_wheel_step` (lumped LuGre) or
   :func:`truckgym.envs.tires._fast_mf.mf_wheel_step` (Magic Formula), switched on
   ``TireTables.kind`` (numba compiles every branch; the unused models get stand-in tables);
4. one wrench per wheel carrier: the two knuckles and the bogie, whose four wheels' forces are
   summed with their moments about the bogie's mean contact point (the same generalised forces
   on a rigid link as four separate wrenches, in one PyBullet call instead of four);
5. the suspension's joint forces (``_contact.suspension_forces``).

The pieces are the same functions the step-by-step path calls (and that the tests compare with
numpy references), so the fused call changes the order of nothing but the dispatch. The wheel
state (spin, bristles) is only updated when the road query succeeded: a status other than 0
means nothing was integrated and the caller takes the general path. The rows of the record
it fills, and the kernel that reduces a step to the vehicle's body record, are ``_record.py``'s
(importable from here too).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from truckgym.envs.roads._fast import RoadTables, contact_kernel
from truckgym.envs.tires._fast import (
    KIND_DISTRIBUTED,
    KIND_LUMPED,
    DistributedTables,
    LumpedTables,
    WheelInputs,
    distributed_wheel_step,
    lumped_wheel_step,
)
from truckgym.envs.tires._fast_mf import MagicFormulaTables, mf_wheel_step
from truckgym.envs.vehicle._contact import (
    envelope_average,
    envelope_points,
    quat_rotation,
    suspension_forces,
    wheel_contact,
)
from truckgym.envs.vehicle._record import (  # noqa: F401 (the record's names, kept here)
    N_RECORD,
    R_ALPHA,
    R_CX,
    R_CY,
    R_CZ,
    R_FRICTION,
    R_FX,
    R_FY,
    R_FZ,
    R_HELD,
    R_MZ,
    R_OMEGA,
    R_SLIP,
    R_THETA,
    R_VX,
    R_VY,
    S_CARRIERS,
    chassis_record,
    vehicle_record,
)

#: ground kinds of :func:`tire_step`
GROUND_ROAD, GROUND_PLANE = 0, 1
#: entries of the float parameter vector
(P_DT, P_R0, P_QA1, P_QA2, P_RR, P_W_STEER_L, P_W_STEER_R, P_SERVO_OMEGA, P_SERVO_ZETA) = range(9)
N_PARAMS = 9
#: :func:`tire_step` status for bad wheel torques (the road query's statuses are -1 and > 0)
STATUS_BAD_TORQUE = -2
#: slip-ratio speed floor [m/s], as WheelSet (_V_SLIP_MIN)
_V_SLIP = 0.1


@njit(cache=True)
def _plane(x, gpar):
    """The plane z = -grade x with uniform adhesion (``ground.PlaneGround``)."""
    n = x.size
    grade, theta = gpar[0], gpar[1]
    inv = 1.0 / np.sqrt(1.0 + grade * grade)
    z = np.empty(n)
    nrm = np.empty((n, 3))
    th = np.empty(n)
    for k in range(n):
        z[k] = -grade * x[k]
        nrm[k, 0] = grade * inv
        nrm[k, 1] = 0.0
        nrm[k, 2] = inv
        th[k] = theta
    return z, nrm, th


class WheelIO(NamedTuple):
    """Per-wheel inputs and the state the step advances (arrays of n, one per wheel)."""

    drive: np.ndarray  # [N m] signed drive torque
    brake: np.ndarray  # [N m] brake friction capacity >= 0
    extra_inertia: np.ndarray  # [kg m^2] the driveline's reflected inertia
    omega: np.ndarray  # [rad/s] wheel spin, advanced in place
    z: np.ndarray  # (2, n, m) bristle states of the tire model, advanced in place: the
    # distributed LuGre's (m nodes), the lumped LuGre's as (2, n, 1), (2, n, 0) for the MF
    spin: np.ndarray  # [rad] display angle, advanced in place
    rec: np.ndarray  # (N_RECORD, n) the step's record, filled


class GroundTables(NamedTuple):
    """The ground the step queries: ``kind`` GROUND_ROAD (``road`` the road's compiled tables,
    :func:`truckgym.envs.roads._fast.tables`) or GROUND_PLANE (``gpar`` = grade, theta)."""

    kind: int
    road: RoadTables
    gpar: np.ndarray


class CarrierTables(NamedTuple):
    """Where the wheels ride: wheel ``i`` at ``offset[i]`` [m] in the centre-of-mass frame of
    carrier ``carrier[i]``; the first ``n_susp`` joints of ``q`` are suspended, the two after
    them steer the front knuckles (carriers 0 and 1)."""

    carrier: np.ndarray  # (n,) int64
    offset: np.ndarray  # (n, 3) [m]
    n_susp: int
    k_tire: np.ndarray  # (n,) [N/m] radial stiffness of the contact (a dual pair: two tires)
    c_tire: np.ndarray  # (n,) [N s/m] radial damping
    fz_nominal: np.ndarray  # (n,) [N] nominal load of the contact-length fit
    spin_inertia: np.ndarray  # (n,) [kg m^2] wheel + tire(s), without the driveline


class TireTables(NamedTuple):
    """The tire model of the step: ``kind`` (``_fast.KIND_*``) picks the kernel, whose tables
    are the real ones; the others' are stand-ins of the same kinds."""

    kind: int
    distributed: DistributedTables
    lumped: LumpedTables
    mf: MagicFormulaTables


class Workspace(NamedTuple):
    """Scratch and output arrays reused every step."""

    xs: np.ndarray  # [m] road sample points
    ys: np.ndarray
    geom: np.ndarray  # (17, n) contact geometry (_contact.wheel_contact)
    wrench: np.ndarray  # (n_carriers, 9) force [N], point [m], torque [N m], world
    gen: np.ndarray  # joint forces [N or N m], order of q


@njit(cache=True)
def tire_step(
    flat, steer_left, steer_right, io, ground, tire, n_iter, par, offsets, susp, carriers, work
):
    """The truck's tire and suspension step (module docstring); returns a status.

    ``flat``: ``Truck.state()``; of it, the carriers' block (n_carriers, 13): each wheel
    carrier's centre of mass [m], orientation quaternion, velocity [m/s] and angular velocity
    [rad/s] (world) — wheel ``i`` sits at ``offset[i]`` [m] in the frame of carrier
    ``carrier[i]`` and spins about its y axis —, and ``q``, ``qd``: the suspension joints, then
    the two steering joints, whose targets are ``steer_left``, ``steer_right`` [rad]. The
    wheels' spin inertia is the tire's plus ``extra_inertia`` [kg m^2] (the driveline's).
    Fills ``rec`` (N_RECORD, n), ``wrench`` (n_carriers, 9: force [N], point [m], torque
    [N m], world) and ``gen`` (the joints' forces [N or N m], order of ``q``); advances the
    wheel spin ``omega`` [rad/s], bristles ``z`` and display angle ``spin`` [rad, mod 2 pi].
    ``tire``: the :class:`TireTables` of the tire model.

    Status: 0 done; STATUS_BAD_TORQUE a drive torque is not finite or a brake capacity is
    negative or not finite (nothing done); otherwise the road query's status (nothing done).
    """
    drive, brake, extra_inertia = io.drive, io.brake, io.extra_inertia
    omega, z, spin, rec = io.omega, io.z, io.spin, io.rec
    carrier, offset = carriers.carrier, carriers.offset
    xs, ys, geom, wrench, gen = work.xs, work.ys, work.geom, work.wrench, work.gen
    n = carrier.shape[0]
    n_car = wrench.shape[0]
    link = flat[S_CARRIERS : S_CARRIERS + 13 * n_car].reshape(n_car, 13)
    s_q = S_CARRIERS + 13 * (n_car + 1)  # after the carriers and the cab
    n_q = (flat.shape[0] - s_q) // 2
    q = flat[s_q : s_q + n_q]
    qd = flat[s_q + n_q :]
    inertia = np.empty(n)
    for i in range(n):
        inertia[i] = carriers.spin_inertia[i] + extra_inertia[i]
    for i in range(n):
        if not (np.isfinite(drive[i]) and brake[i] >= 0.0 and np.isfinite(brake[i])):
            return STATUS_BAD_TORQUE
    centre = np.empty((n, 3))
    quat = np.empty((n, 4))
    vel = np.empty((n, 3))
    r = np.empty((3, 3))
    for i in range(n):
        c = carrier[i]
        quat_rotation(link[c], 3, r)
        ax = r[0, 0] * offset[i, 0] + r[0, 1] * offset[i, 1] + r[0, 2] * offset[i, 2]
        ay = r[1, 0] * offset[i, 0] + r[1, 1] * offset[i, 1] + r[1, 2] * offset[i, 2]
        az = r[2, 0] * offset[i, 0] + r[2, 1] * offset[i, 1] + r[2, 2] * offset[i, 2]
        centre[i, 0], centre[i, 1], centre[i, 2] = link[c, 0] + ax, link[c, 1] + ay, link[c, 2] + az
        wx, wy, wz = link[c, 10], link[c, 11], link[c, 12]
        vel[i, 0] = link[c, 7] + wy * az - wz * ay  # [m/s] v + omega x arm
        vel[i, 1] = link[c, 8] + wz * ax - wx * az
        vel[i, 2] = link[c, 9] + wx * ay - wy * ax
        for k in range(4):  # the spin axis is the carrier's y axis
            quat[i, k] = link[c, 3 + k]
    envelope_points(centre, quat, offsets, xs, ys)
    if ground.kind == GROUND_PLANE:
        zs, ns, ths = _plane(xs, ground.gpar)
    else:
        road = ground.road
        zs, ns, ths, _, status = contact_kernel(xs, ys, road.hidx[:0], road)
        if status != 0:
            return status
    zg = np.empty(n)
    ng = np.empty((n, 3))
    tg = np.empty(n)
    envelope_average(zs, ns, ths, offsets.shape[0], zg, ng, tg)
    dt = par[P_DT]
    wheel_contact(
        centre,
        quat,
        vel,
        zg,
        ng,
        par[P_R0],
        carriers.k_tire,
        carriers.c_tire,
        carriers.fz_nominal,
        par[P_QA1],
        par[P_QA2],
        geom,
    )
    cap = np.empty(n)
    rr = par[P_RR]
    for i in range(n):
        cap[i] = brake[i] + rr * geom[9, i] * geom[11, i]  # [N m] brake + rolling resistance
    out = np.empty((5, n))
    w = WheelInputs(
        dt, geom[12], geom[13], geom[9], geom[10], drive, cap, tg, geom[11], inertia, n_iter
    )
    if tire.kind == KIND_DISTRIBUTED:
        distributed_wheel_step(w, omega, z, tire.distributed, out)
    elif tire.kind == KIND_LUMPED:
        lumped_wheel_step(w, omega, z[:, :, 0], tire.lumped, out)
    else:
        mf_wheel_step(w, omega, tire.mf, out)
    wrench[:, :] = 0.0
    counts = np.zeros(wrench.shape[0])
    for i in range(n):
        c = carrier[i]
        counts[c] += 1.0
        for k in range(3):
            wrench[c, 3 + k] += geom[k, i]
    for c in range(wrench.shape[0]):
        for k in range(3):
            wrench[c, 3 + k] /= counts[c]
    for i in range(n):
        vx, vy, fzi = geom[12, i], geom[13, i], geom[9, i]
        fx, fy, mz = out[0, i], out[1, i], out[2, i]
        rec[R_FX, i], rec[R_FY, i], rec[R_FZ, i], rec[R_MZ, i] = fx, fy, fzi, mz
        rec[R_OMEGA, i] = omega[i]
        spin[i] = (spin[i] + omega[i] * dt) % (2.0 * np.pi)
        rec[R_SLIP, i] = (omega[i] * geom[11, i] - vx) / max(abs(vx), _V_SLIP)
        rec[R_ALPHA, i] = np.arctan2(vy, abs(vx))
        rec[R_FRICTION, i] = out[3, i]
        rec[R_THETA, i] = tg[i]
        rec[R_VX, i], rec[R_VY, i] = vx, vy
        rec[R_CX, i], rec[R_CY, i], rec[R_CZ, i] = geom[0, i], geom[1, i], geom[2, i]
        rec[R_HELD, i] = out[4, i]
        # x_w, y_w (rows 3-8) and the normal x_w x y_w
        nx = geom[4, i] * geom[8, i] - geom[5, i] * geom[7, i]
        ny = geom[5, i] * geom[6, i] - geom[3, i] * geom[8, i]
        nz = geom[3, i] * geom[7, i] - geom[4, i] * geom[6, i]
        f0 = fx * geom[3, i] + fy * geom[6, i] + fzi * nx
        f1 = fx * geom[4, i] + fy * geom[7, i] + fzi * ny
        f2 = fx * geom[5, i] + fy * geom[8, i] + fzi * nz
        c = carrier[i]
        rx = geom[0, i] - wrench[c, 3]  # [m] lever from the carrier's application point
        ry = geom[1, i] - wrench[c, 4]
        rz = geom[2, i] - wrench[c, 5]
        wrench[c, 0] += f0
        wrench[c, 1] += f1
        wrench[c, 2] += f2
        wrench[c, 6] += mz * nx + ry * f2 - rz * f1
        wrench[c, 7] += mz * ny + rz * f0 - rx * f2
        wrench[c, 8] += mz * nz + rx * f1 - ry * f0
    m = carriers.n_susp
    g = suspension_forces(q[:m], qd[:m], susp, dt)
    gen[:m] = g
    # the steering actuators hold the knuckles (wheels 0 and 1 on carriers 0 and 1) against
    # the tire's moment about the kingpin (the knuckle's z axis through the wheel centre)
    w_s, zeta = par[P_SERVO_OMEGA], par[P_SERVO_ZETA]
    targets = (steer_left, steer_right)
    w_steer = (par[P_W_STEER_L], par[P_W_STEER_R])
    for i in range(2):
        quat_rotation(link[carrier[i]], 3, r)
        rx, ry, rz = geom[0, i] - centre[i, 0], geom[1, i] - centre[i, 1], geom[2, i] - centre[i, 2]
        fx, fy, mz = out[0, i], out[1, i], out[2, i]
        f0 = fx * geom[3, i] + fy * geom[6, i]
        f1 = fx * geom[4, i] + fy * geom[7, i]
        f2 = fx * geom[5, i] + fy * geom[8, i]
        nx = geom[4, i] * geom[8, i] - geom[5, i] * geom[7, i]
        ny = geom[5, i] * geom[6, i] - geom[3, i] * geom[8, i]
        nz = geom[3, i] * geom[7, i] - geom[4, i] * geom[6, i]
        f0, f1, f2 = f0 + geom[9, i] * nx, f1 + geom[9, i] * ny, f2 + geom[9, i] * nz
        tx = ry * f2 - rz * f1 + mz * nx
        ty = rz * f0 - rx * f2 + mz * ny
        tz = rx * f1 - ry * f0 + mz * nz
        kingpin = tx * r[0, 2] + ty * r[1, 2] + tz * r[2, 2]  # [N m]
        j = m + i
        gen[j] = steer_servo(q[j], qd[j], targets[i], w_steer[i], w_s, zeta, dt) - kingpin
    return 0


@njit(cache=True)
def steer_servo(angle, rate, target, w, omega_s, zeta, dt):
    """Torque [N m] of the steering actuator on one knuckle: a PD servo of natural frequency
    ``omega_s`` [rad/s] and damping ratio ``zeta`` about the kingpin, whose inertia is 1/``w``
    (``w`` [1/(kg m^2)] the joint's diagonal of the multibody's inverse mass matrix). The
    caller adds the cancellation of the tire's kingpin moment (a stiff power-steering
    linkage holds the wheel where the driver steers it).

    Implicit in the step, as the axle dampers: with PyBullet's semi-implicit Euler
    (rate' = rate + dt w tau, angle' = angle + dt rate') the torque solves
    tau = -K (angle' - target) - C rate', K = omega_s^2 / w, C = 2 zeta omega_s / w, so the
    servo is stable for any bandwidth and step; the other joint forces enter explicitly.
    """
    k = omega_s * omega_s / w  # [N m/rad]
    c = 2.0 * zeta * omega_s / w  # [N m s/rad]
    return -(k * (angle - target + dt * rate) + c * rate) / (1.0 + dt * w * (c + dt * k))
