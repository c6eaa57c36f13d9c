"""The tire-contact backends of the truck body, behind one small interface.

Each backend's ``step(drive, brake, extra_inertia, left, right)`` applies one physics step's
tire forces and joint forces to the body (before the client's ``stepSimulation``) and returns
the :class:`TireRecord` of the step, or ``None`` when it could not (the fused kernel off the
road corridor: the general backend then takes the step):

* :class:`FusedContact` -- tires, suspension and steering servo in one compiled call
  (``_step.tire_step``), for the built-in tire models (distributed and lumped LuGre, Magic
  Formula) on a road or a plane;
* :class:`GeneralContact` -- our tires on any ground with a ``contact(x, y)`` query and any
  tire model, step by step (the compiled wheel set where it has one, else numpy);
* :class:`BulletContact` -- the baseline: Bullet's own contact friction on cylinder wheels
  (``contact_bullet.py``).

The record they return is ``tire_record.py``'s :class:`TireRecord`.

Arguments: ``drive`` [N m] signed drive torque and ``brake`` [N m] friction capacity per wheel,
``extra_inertia`` [kg m^2] per wheel or None, ``left``, ``right`` [rad] the knuckle targets.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from truckgym.envs.tires._fast import (
    KIND_DISTRIBUTED,
    KIND_LUMPED,
    KIND_MAGIC_FORMULA,
    empty_distributed,
    empty_lumped,
)
from truckgym.envs.tires._fast_mf import empty_tables as empty_mf
from truckgym.envs.vehicle import _record, _step
from truckgym.envs.vehicle._contact import (
    envelope_average,
    envelope_points,
    tire_wrench,
    wheel_contact,
)
from truckgym.envs.vehicle._packed import pack, tire_step_packed, views
from truckgym.envs.vehicle.contact_bullet import BulletContact
from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.steering import servo_torques
from truckgym.envs.vehicle.tire_record import TireRecord, check_torques, rotation_matrix

#: the compiled tire models' stand-in tables, by kind, in the order of ``_step.TireTables``
_STAND_INS = {
    KIND_DISTRIBUTED: empty_distributed,
    KIND_LUMPED: empty_lumped,
    KIND_MAGIC_FORMULA: empty_mf,
}


_F64 = np.dtype(np.float64)
_WheelIO = _step.WheelIO
_new_tuple = tuple.__new__
if _WheelIO._fields != ("drive", "brake", "extra_inertia", "omega", "z", "spin", "rec"):
    raise ImportError("FusedContact.step builds WheelIO in another order than its fields")
_TORQUE, _WORLD = pb.TORQUE_CONTROL, pb.WORLD_FRAME


def _own(a, buffer: np.ndarray) -> np.ndarray:
    """``a`` itself when it is a writable C-contiguous float64 vector (what the vehicle passes),
    else copied into ``buffer``: the kernel's argument types never change. None is zero."""
    if a is None:
        buffer[:] = 0.0
        return buffer
    if type(a) is np.ndarray and a.dtype is _F64 and a.ndim == 1:
        flags = a.flags
        if flags.c_contiguous and flags.writeable:
            return a
    buffer[:] = a
    return buffer


def _compiled(dispatcher, args):
    """The compiled function of ``dispatcher`` for the types of ``args``, called directly.

    Numba's dispatcher types every argument on every call; for the kernel's named tables
    (tuples of ~50 arrays) that costs more than the kernel itself (measured 73 against 28 us per
    call). The step's arguments keep their types (the same arrays, copied inputs), so the
    overload is resolved once."""
    from numba import typeof

    return dispatcher.overloads[tuple(typeof(a) for a in args)].entry_point


class FusedContact:
    """The one-call step (``_step.tire_step``), or None where it does not apply (see
    :meth:`build`)."""

    def __init__(self, truck, ground: _step.GroundTables):
        self.truck = t = truck
        ws = t.wheels
        p = t.p
        par = np.zeros(_step.N_PARAMS)
        par[_step.P_DT], par[_step.P_R0] = t.dt, t.r0
        par[_step.P_QA1], par[_step.P_QA2] = p.contact_length
        par[_step.P_RR] = t.wheel.rolling_resistance
        par[_step.P_W_STEER_L], par[_step.P_W_STEER_R] = t.w_steer
        par[_step.P_SERVO_OMEGA] = 2.0 * math.pi * p.steer_servo[0]
        par[_step.P_SERVO_ZETA] = p.steer_servo[1]
        links = t.index.carrier_links
        carrier = np.array([links.index(k) for k in t.index.carrier_idx], dtype=np.int64)
        offset = t.wheel_offsets(links, carrier)
        n = len(carrier)
        work = _step.Workspace(
            np.zeros(n * len(t.envelope_offsets)),
            np.zeros(n * len(t.envelope_offsets)),
            np.zeros((17, n)),
            np.zeros((len(links), 9)),
            np.zeros(len(t.index.joint_idx)),
        )
        self.carriers = _step.CarrierTables(
            carrier,
            offset,
            len(t.layout.suspension_joints),
            t.k_wheel,
            t.c_wheel,
            t.fz_nominal_wheel,
            t.spin_inertia_wheel,
        )
        self.ground = ground
        self.par = par
        self.links = links
        # the step's inputs are copied into these, so the kernel always sees the same types
        self._io = (np.zeros(n), np.zeros(n), np.zeros(n))  # drive, brake, extra inertia
        # the tire model's tables, stand-ins of the same kinds for the other models
        kind = self._kind = ws.kernel_kind
        tires = [stand_in() for stand_in in _STAND_INS.values()]
        tires[kind] = ws.kernel_tables
        #: the tire model's kernel and tables, as the step sees them
        self.tire_tables = _step.TireTables(kind, *tires)
        self._z_none = np.zeros((2, n, 0))  # the Magic Formula has no bristles
        # the constant tables and the scratch arrays in two flat buffers (_packed.py): a call
        # unboxes three arrays instead of some fifty
        self._packed = packed = pack(
            ground=ground,
            tire=self.tire_tables,
            par=par,
            offsets=t.envelope_offsets,
            susp=t.suspension.tables,
            carriers=self.carriers,
            work=work,
        )
        self.work = views(packed, "work")
        self._wrench, self._gen = self.work.wrench, self.work.gen  # (the step's outputs)
        self._rec_shape = (_record.N_RECORD, n)
        self._n_iter = ws.n_iter
        self._tail = (ws.n_iter, *self._packed)  # the call's constant arguments
        self._entry = None  # the compiled kernel for these types, once resolved
        self._n = n
        self._joints = t.index.joint_idx

    @classmethod
    def build(cls, truck) -> FusedContact | None:
        """The backend for ``truck`` on its ground, or None: a tire model without a compiled
        kernel (Bullet's contact, a registered model), the numpy backend, or a ground without
        a compiled contact query (any object with ``contact(x, y)`` still works through
        :class:`GeneralContact`)."""
        from truckgym.envs.roads import Road

        ws = truck.wheels
        if ws is None or ws.backend != "numba" or ws.kernel_kind not in _STAND_INS:
            return None
        ground = truck.ground
        if isinstance(ground, Road):
            from truckgym.envs.roads._fast import tables

            g = _step.GroundTables(_step.GROUND_ROAD, tables(ground), np.zeros(2))
        elif isinstance(ground, PlaneGround):
            from truckgym.envs.roads._fast import empty_tables

            plane = np.array([ground.grade, ground.theta])
            g = _step.GroundTables(_step.GROUND_PLANE, empty_tables(), plane)
        else:
            return None
        return cls(truck, g)

    def bristles(self) -> np.ndarray:
        """The tire model's bristle states as the step advances them, (2, n, m), a view of
        the model's own: the distributed LuGre's nodes, the lumped LuGre's (2, n) as
        (2, n, 1), nothing (2, n, 0) for the Magic Formula."""
        if self._kind == KIND_DISTRIBUTED:
            return self.truck.wheels.model.z
        if self._kind == KIND_LUMPED:
            return self.truck.wheels.model.z[:, :, None]
        return self._z_none

    def step(self, drive, brake, extra_inertia, left, right) -> TireRecord | None:
        t = self.truck
        buf = self._io
        rec = np.empty(self._rec_shape)
        io = _new_tuple(  # WheelIO's fields in order, without its Python-level __new__
            _WheelIO,
            (
                _own(drive, buf[0]),
                _own(brake, buf[1]),
                _own(extra_inertia, buf[2]),
                t.wheels.omega,
                self.bristles(),
                t.spin_angle,
                rec,
            ),
        )
        args = (t.state(), float(left), float(right), io, *self._tail)
        if self._entry is None:
            status = tire_step_packed(*args)
            self._entry = _compiled(tire_step_packed, args)
        else:
            try:
                status = self._entry(*args)
            except TypeError:  # an argument changed type (a new road's tables): re-resolve
                self._entry = None
                return self.step(drive, brake, extra_inertia, left, right)
        if status != 0:
            if status == _step.STATUS_BAD_TORQUE:
                check_torques(drive, brake)
            return None
        cid, body = t.cid, t.body
        pb.setJointMotorControlArray(
            body, self._joints, _TORQUE, forces=self._gen.tolist(), physicsClientId=cid
        )
        force, torque = pb.applyExternalForce, pb.applyExternalTorque
        for link_index, w in zip(self.links, self._wrench.tolist(), strict=True):
            force(body, link_index, w[0:3], w[3:6], _WORLD, physicsClientId=cid)
            torque(body, link_index, w[6:9], _WORLD, physicsClientId=cid)
        return TireRecord(t.time + t.dt, rec, drive)


class GeneralContact:
    """Our tires, step by step: any ground with ``contact(x, y)``, any tire model."""

    def __init__(self, truck):
        self.truck = t = truck
        n = t.layout.n_wheels
        k = len(t.envelope_offsets)
        self.geom = np.zeros((17, n))  # per-step contact geometry (see _contact.py)
        self._inertia = t.spin_inertia_wheel  # [kg m^2]
        self._env_x = np.zeros(n * k)  # [m] sample points, reused every step
        self._env_y = np.zeros(n * k)
        self._force = np.zeros((n, 3))
        self._torque = np.zeros((n, 3))
        self._wheel_centre = None

    def step(self, drive, brake, extra_inertia, left, right) -> TireRecord:
        t = self.truck
        check_torques(drive, brake)
        flat = t.state()
        q, qd = flat[t.s_q : t.s_qd], flat[t.s_qd :]
        out = self._apply_tires(drive, brake, extra_inertia)
        kingpin = self._kingpin_moments(flat)
        n_s = len(t.layout.suspension_joints)
        omega_s, zeta = 2.0 * math.pi * t.p.steer_servo[0], t.p.steer_servo[1]
        servo = servo_torques(q, qd, n_s, left, right, t.w_steer, omega_s, zeta, t.dt)
        gen = [
            *t.suspension.forces(q[:n_s], qd[:n_s]).tolist(),
            servo[0] - kingpin[0],
            servo[1] - kingpin[1],
        ]
        pb.setJointMotorControlArray(
            t.body, t.index.joint_idx, pb.TORQUE_CONTROL, forces=gen, physicsClientId=t.cid
        )
        return out

    def _kingpin_moments(self, flat: np.ndarray) -> tuple[float, float]:
        """The front tires' moments [N m] about their kingpins (knuckle z axes through the
        wheel centres), from the wrenches of the last ``_apply_tires``."""
        out = []
        s0 = _record.S_CARRIERS
        for i in range(2):
            c = flat[s0 + 13 * i : s0 + 13 * (i + 1)]
            axis = rotation_matrix(c[3:7])[:, 2]
            arm = self.geom[0:3, i] - self._wheel_centre[i]
            moment = np.cross(arm, self._force[i]) + self._torque[i]
            out.append(float(moment @ axis))
        return out[0], out[1]

    def _apply_tires(self, drive, brake, extra_inertia) -> TireRecord:
        t = self.truck
        cid, body = t.cid, t.body
        n = t.layout.n_wheels
        states = pb.getLinkStates(
            body,
            t.index.wheel_idx,
            computeLinkVelocity=1,
            computeForwardKinematics=1,
            physicsClientId=cid,
        )
        flat = np.array([(*st[0], *st[1], *st[6]) for st in states])  # one conversion (n, 10)
        centre = np.ascontiguousarray(flat[:, 0:3])  # [m] wheel centres
        self._wheel_centre = centre
        quat = np.ascontiguousarray(flat[:, 3:7])
        vel = np.ascontiguousarray(flat[:, 7:10])  # [m/s] hub velocities
        zg, normal, theta = self._enveloped_road(centre, quat)
        geom = self.geom
        qa1, qa2 = t.p.contact_length
        wheel_contact(
            centre,
            quat,
            vel,
            np.ascontiguousarray(zg, dtype=float),
            np.ascontiguousarray(normal, dtype=float),
            t.r0,
            t.k_wheel,
            t.c_wheel,
            t.fz_nominal_wheel,
            qa1,
            qa2,
            geom,
        )
        fz = geom[9].copy()
        if extra_inertia is None:
            inertia = self._inertia
        else:
            inertia = t.spin_inertia_wheel + np.asarray(extra_inertia, dtype=float)
        theta = np.asarray(theta, dtype=float)
        ws = t.wheels
        if ws.backend == "numba":
            out = ws.step_compiled(
                t.dt, geom[12], geom[13], fz, geom[10], drive, brake, theta, geom[11], inertia
            )
            fx, fy, mz, friction, held = out[0], out[1], out[2], out[3], out[4]
            omega = ws.omega.copy()
            slip = (omega * geom[11] - geom[12]) / np.maximum(np.abs(geom[12]), 0.1)
            slip_angle = np.arctan2(geom[13], np.abs(geom[12]))
        else:
            res = ws.step(
                t.dt,
                geom[12],
                geom[13],
                fz,
                geom[10],
                drive,
                brake,
                theta,
                radius=geom[11],
                check=False,
                inertia=inertia,
            )
            fx, fy, mz, friction = res.fx, res.fy, res.mz, res.friction_torque
            omega, slip, slip_angle = res.omega, res.slip_ratio, res.slip_angle
            held = res.locked
        force, torque = self._force, self._torque
        tire_wrench(geom, fx, fy, mz, force, torque)
        contact = geom[0:3].T.copy()
        forces, torques, points = force.tolist(), torque.tolist(), contact.tolist()
        world = pb.WORLD_FRAME
        for k, link in enumerate(t.index.carrier_idx):
            pb.applyExternalForce(body, link, forces[k], points[k], world, physicsClientId=cid)
            pb.applyExternalTorque(body, link, torques[k], world, physicsClientId=cid)
        t.spin_angle[:] = (t.spin_angle + omega * t.dt) % (2 * np.pi)
        rec = np.empty((_record.N_RECORD, n))
        rec[_record.R_FX], rec[_record.R_FY], rec[_record.R_FZ], rec[_record.R_MZ] = fx, fy, fz, mz
        rec[_record.R_OMEGA], rec[_record.R_SLIP], rec[_record.R_ALPHA] = omega, slip, slip_angle
        rec[_record.R_FRICTION], rec[_record.R_THETA] = friction, theta
        rec[_record.R_VX], rec[_record.R_VY] = geom[12], geom[13]
        rec[_record.R_CX : _record.R_CZ + 1] = geom[0:3]
        rec[_record.R_HELD] = held
        return TireRecord(t.time + t.dt, rec, drive)

    def _enveloped_road(self, centre: np.ndarray, quat: np.ndarray):
        """Road height, normal and adhesion under each wheel, averaged over the patch length.

        A tire envelopes road wavelengths shorter than its contact patch; a point follower on
        the piecewise-linear ISO 8608 profile would instead feed every sample kink into the
        axle as a velocity jump, and the cab's weighted acceleration would then depend on the
        physics step. Averaging the surface at points spread over the static patch length
        along the wheel heading (uniform pressure) removes that.
        """
        t = self.truck
        n = centre.shape[0]
        envelope_points(centre, quat, t.envelope_offsets, self._env_x, self._env_y)
        z, nrm, th = t.ground.contact(self._env_x, self._env_y)
        zg, ng, tg = np.empty(n), np.empty((n, 3)), np.empty(n)
        envelope_average(
            np.ascontiguousarray(z, dtype=float),
            np.ascontiguousarray(nrm, dtype=float),
            np.ascontiguousarray(th, dtype=float),
            len(t.envelope_offsets),
            zg,
            ng,
            tg,
        )
        return zg, ng, tg


__all__ = [
    "BulletContact",
    "FusedContact",
    "GeneralContact",
    "TireRecord",
    "check_torques",
    "rotation_matrix",
]
