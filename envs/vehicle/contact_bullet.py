"""The baseline contact backend: Bullet's own friction and compliant contact on cylinder
wheels (``tire_model="bullet"``), behind the interface of ``contact.py``'s backends."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from truckgym.envs.vehicle import _record
from truckgym.envs.vehicle.steering import servo_torques
from truckgym.envs.vehicle.tire_record import TireRecord, check_torques, rotation_matrix


class BulletContact:
    """Baseline: Bullet's friction and compliant contact on cylinder wheels; drive and brake
    act on the spin joints (the kingpin moments are not known before Bullet's step)."""

    def __init__(self, truck):
        self.truck = t = truck
        for k, link in enumerate(t.index.wheel_idx):
            pb.changeDynamics(
                t.body,
                link,
                lateralFriction=0.8,  # mu of dry asphalt for the truck tire (Pac2002 PDX1 0.78)
                rollingFriction=t.wheel.rolling_resistance * t.r0,
                spinningFriction=0.0,
                contactStiffness=float(t.k_wheel[k]),
                contactDamping=float(t.c_wheel[k]),
                physicsClientId=t.cid,
            )

    def step(self, drive, brake, extra_inertia, left, right) -> TireRecord:
        t = self.truck
        check_torques(drive, brake)
        flat = t.state()
        q, qd = flat[t.s_q : t.s_qd], flat[t.s_qd :]
        out = self._bullet_tires(drive, brake)
        n_s = len(t.layout.suspension_joints)
        omega_s, zeta = 2.0 * math.pi * t.p.steer_servo[0], t.p.steer_servo[1]
        servo = servo_torques(q, qd, n_s, left, right, t.w_steer, omega_s, zeta, t.dt)
        gen = [*t.suspension.forces(q[:n_s], qd[:n_s]).tolist(), servo[0], servo[1]]
        pb.setJointMotorControlArray(
            t.body, t.index.joint_idx, pb.TORQUE_CONTROL, forces=gen, physicsClientId=t.cid
        )
        return out

    def _bullet_tires(self, drive, brake) -> TireRecord:
        t = self.truck
        cid, body = t.cid, t.body
        n = t.layout.n_wheels
        spin = pb.getJointStates(body, t.index.spin_idx, physicsClientId=cid)
        omega = np.array([s[1] for s in spin])
        # brake: a velocity motor towards zero spin with the brake's friction capacity
        cap = brake + t.wheel.rolling_resistance * t.design_wheel_load * t.r0
        pb.setJointMotorControlArray(
            body,
            t.index.spin_idx,
            pb.VELOCITY_CONTROL,
            targetVelocities=[0.0] * n,
            forces=cap.tolist(),
            physicsClientId=cid,
        )
        states = pb.getLinkStates(
            body, t.index.wheel_idx, computeForwardKinematics=1, physicsClientId=cid
        )
        for k in range(n):
            if drive[k] != 0.0:
                rot = rotation_matrix(states[k][1])
                pb.applyExternalTorque(
                    body,
                    t.index.wheel_idx[k],
                    (drive[k] * rot[:, 1]).tolist(),
                    pb.WORLD_FRAME,
                    physicsClientId=cid,
                )
        rec = np.zeros((_record.N_RECORD, n))  # Bullet's contact: only loads and spin are known
        wheel_idx = t.index.wheel_idx
        for pt in pb.getContactPoints(bodyA=body, physicsClientId=cid):
            if pt[3] in wheel_idx:
                rec[_record.R_FZ, wheel_idx.index(pt[3])] += pt[9]
        rec[_record.R_OMEGA], rec[_record.R_FRICTION], rec[_record.R_THETA] = omega, cap, 1.0
        return TireRecord(t.time + t.dt, rec, drive)


__all__ = ["BulletContact"]
