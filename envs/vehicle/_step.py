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
means nothing was integrated and the caller takes the general path.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from truckgym.envs.roads._fast import contact_kernel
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
    suspension_forces,
    wheel_contact,
)

#: ground kinds of :func:`tire_step`
GROUND_ROAD, GROUND_PLANE = 0, 1
#: rows of the per-wheel record :func:`tire_step` fills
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
#: entries of the float parameter vector
(P_DT, P_R0, P_QA1, P_QA2, P_RR, P_W_STEER_L, P_W_STEER_R, P_SERVO_OMEGA, P_SERVO_ZETA) = range(9)
N_PARAMS = 9
#: where the wheel carriers start in ``Truck.state()`` (after the chassis' 13 values)
S_CARRIERS = 13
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


@njit(cache=True)
def _rot(q, o, r):
    """Rotation matrix of the quaternion q[o:o+4] (x, y, z, w) into r (3, 3)."""
    x, y, z, w = q[o], q[o + 1], q[o + 2], q[o + 3]
    r[0, 0], r[0, 1], r[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    r[1, 0], r[1, 1], r[1, 2] = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    r[2, 0], r[2, 1], r[2, 2] = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)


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
    """The ground the step queries: ``kind`` GROUND_ROAD (the road's compiled tables,
    :func:`truckgym.envs.roads._fast.tables`) or GROUND_PLANE (``gpar`` = grade, theta)."""

    kind: int
    samp: np.ndarray
    hkeys: np.ndarray
    hidx: np.ndarray
    seg_s0: np.ndarray
    seg: np.ndarray
    prof: np.ndarray
    zones: np.ndarray
    el_s: np.ndarray
    el: np.ndarray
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
        _rot(link[c], 3, r)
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
        g = ground
        zs, ns, ths, _, status = contact_kernel(
            xs,
            ys,
            g.hidx[:0],
            g.samp,
            g.hkeys,
            g.hidx,
            g.seg_s0,
            g.seg,
            g.prof,
            g.zones,
            g.el_s,
            g.el,
            g.gpar,
        )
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
    if tire.kind == KIND_DISTRIBUTED:
        t = tire.distributed
        distributed_wheel_step(
            dt,
            geom[12],
            geom[13],
            geom[9],
            geom[10],
            drive,
            cap,
            tg,
            geom[11],
            inertia,
            n_iter,
            omega,
            z,
            t.mu_c,
            t.mu_s,
            t.v_s,
            t.alpha_s,
            t.delta0,
            t.delta1,
            t.delta2,
            t.cell_lever,
            t.mz_xi,
            t.mz_k,
            t.mz_coef,
            t.q0,
            t.coef,
            out,
        )
    else:
        w = WheelInputs(
            dt, geom[12], geom[13], geom[9], geom[10], drive, cap, tg, geom[11], inertia, n_iter
        )
        if tire.kind == KIND_LUMPED:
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
    u = susp
    g = suspension_forces(
        q[:m],
        qd[:m],
        u.js,
        u.ks,
        u.pre,
        u.travel,
        u.jd,
        u.cd,
        u.deg_c,
        u.deg_e,
        u.w_damp,
        dt,
        u.x_tab,
        u.f_tab,
        u.pitch_index,
        u.pitch_damping,
        u.pitch_travel,
        u.half_spread,
    )
    gen[:m] = g
    # the steering actuators hold the knuckles (wheels 0 and 1 on carriers 0 and 1) against
    # the tire's moment about the kingpin (the knuckle's z axis through the wheel centre)
    w_s, zeta = par[P_SERVO_OMEGA], par[P_SERVO_ZETA]
    targets = (steer_left, steer_right)
    w_steer = (par[P_W_STEER_L], par[P_W_STEER_R])
    for i in range(2):
        _rot(link[carrier[i]], 3, r)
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
def chassis_record(
    b, cab, com_offset, seat_local, prev, dt, fz, brake, friction, omega, rr_r0, heat, power, out
):
    """The vehicle's per-step body record from the chassis and cab states.

    ``b``, ``cab`` (13,): chassis and cab CG position [m], quaternion, velocity [m/s],
    angular velocity [rad/s] (world), as ``Truck.state``. ``prev`` (7,): a flag (1 when it holds
    the last step's velocities), the chassis CG and seat velocities [m/s] of the last step;
    updated in place. ``fz`` (n,) [N] wheel loads, left and right of each axle in turn. Fills
    ``out`` (``n_chassis(n // 2)``,): see the C_
    indices; accelerations are finite differences of the velocities over ``dt`` (seat: in cab
    axes, without gravity, as ISO 2631 wants the accelerometer's motion).

    Brake heat: of the friction torque ``friction`` [N m] the wheel integrator applied (brake
    capacity ``brake`` [N m] plus rolling resistance ``rr_r0`` f_r r0 F_z), the brake's share
    times the spin ``omega`` [rad/s] is the drum's heat flow ``power`` [W]; ``heat`` [J]
    accumulates ``power dt``.
    """
    for i in range(fz.shape[0]):
        cap = brake[i] + rr_r0 * fz[i]
        share = brake[i] / cap if cap > 0.0 else 0.0
        power[i] = abs(friction[i] * omega[i]) * share
        heat[i] += power[i] * dt
    r = np.empty((3, 3))
    rc = np.empty((3, 3))
    _rot(b, 3, r)
    _rot(cab, 3, rc)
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
    """:func:`chassis_record` from ``Truck.state()`` (``flat``, the cab from ``s_cab``), the
    step's tire record ``rec`` (N_RECORD, n) and one memory vector ``mem``: the CG offset (3)
    [m], seat point in the cab (3) [m], ``prev`` (7), dt [s], f_r r0 [m], the heat (n) [J]
    (the M_ offsets). Seven arguments instead of fourteen: each array argument costs its
    unboxing on every call from Python."""
    n = rec.shape[1]
    chassis_record(
        flat[:S_CARRIERS],
        flat[s_cab : s_cab + 13],
        mem[M_COM : M_COM + 3],
        mem[M_SEAT : M_SEAT + 3],
        mem[M_PREV : M_PREV + 7],
        mem[M_DT],
        rec[R_FZ],
        brake,
        rec[R_FRICTION],
        rec[R_OMEGA],
        mem[M_RR],
        mem[M_HEAT : M_HEAT + n],
        power,
        out,
    )
