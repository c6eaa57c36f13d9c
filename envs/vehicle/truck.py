"""The truck in PyBullet, with our tires.

PyBullet integrates the multibody (chassis with the payload, suspended cab, solid front axle
with steering knuckles, balanced tandem bogie, six wheels: ``urdf.py``). Everything at the
tires is ours: each physics step, for all six wheels at once,

1. the wheel-centre states come from PyBullet, the road from the ground's ``contact`` query;
2. contact geometry: the point of the wheel's circle nearest the road plane, the penetration,
   the wheel frame (x forward in the road plane, y left, n the road normal);
3. normal load from the tire's radial stiffness and damping, patch length from the MF 5.2
   contact-length formula, effective rolling radius r0 - delta/3;
4. :class:`truckgym.envs.tires.WheelSet` integrates wheel spin and bristle states together
   (implicitly, brake as a friction element) and returns F_x, F_y, M_z;
5. F_x, F_y, F_z and M_z are applied at the contact point on the wheel carrier (knuckle or
   bogie), so drive and brake reactions load the axle as on a live axle; the PyBullet wheel
   links carry mass and rotate only for display.

Bullet's own contact friction is switched off for the wheels (they do not collide), except with
``tire_model="bullet"``, the baseline: there the wheels are cylinders that touch the terrain mesh
with Bullet's friction and compliant contact, and drive and brake act on the spin joints.

Suspension springs (with preloads computed from the multibody's own masses, so the truck rests
at design height with all joints at zero), degressive dampers and bump stops are applied as
joint forces. Every PyBullet call names its ``physicsClientId``.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from truckgym.envs.tires import TIRE_MODELS, WheelParams, WheelSet, make_tire_model
from truckgym.envs.validation import finite_array, scalar_in_range
from truckgym.envs.vehicle import _step
from truckgym.envs.vehicle._contact import (
    envelope_average,
    envelope_points,
    suspension_forces,
    tire_wrench,
    wheel_contact,
)
from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.params import G, TruckParams
from truckgym.envs.vehicle.urdf import WHEELS, urdf_file

ALL_TIRE_MODELS = (*TIRE_MODELS, "bullet")
SUSPENSION_JOINTS = (
    "cab_heave", "cab_pitch", "cab_roll",
    "front_heave", "front_roll",
    "rear_heave", "rear_roll", "rear_pitch",
)  # fmt: skip
STEER_JOINTS = ("steer_fl", "steer_fr")
SPIN_JOINTS = tuple(f"spin_{w}" for w in WHEELS)
WHEEL_LINKS = tuple(f"wheel_{w}" for w in WHEELS)
CARRIER_LINKS = ("knuckle_fl", "knuckle_fr", "bogie", "bogie", "bogie", "bogie")
REQUIRED_LINKS = ("chassis", "cab", "front_axle", "bogie", *WHEEL_LINKS, *CARRIER_LINKS[:2])
DRIVEN = np.array([False, False, True, True, True, True])  # 6x4: the tandem drives
_CAB_HEAVE, _CAB_PITCH, _CAB_ROLL, _F_HEAVE, _F_ROLL, _R_HEAVE, _R_ROLL, _R_PITCH = range(8)
_ORIGIN = (0.0, 0.0, 0.0)
_ZERO6 = np.zeros(6)
_ZERO6.flags.writeable = False
#: layout of :meth:`Truck.state`: chassis (13), the three wheel carriers (knuckle_fl,
#: knuckle_fr, bogie: 13 each), cab (13), q (10), qd (10) of the suspension joints (8) and the
#: steering joints (2)
S_CARRIERS = _step.S_CARRIERS
S_CAB = S_CARRIERS + 3 * 13
S_Q = S_CAB + 13
_N_SUSP = len(SUSPENSION_JOINTS)
S_QD = S_Q + _N_SUSP + len(STEER_JOINTS)  # q: suspension joints, then steering joints
_S_SIZE = S_QD + _N_SUSP + len(STEER_JOINTS)
_ENVELOPE_POINTS = 5  # road samples averaged under each patch (see Truck._enveloped_road)
#: Default physics rate [Hz], chosen by the time-step study in docs/vehicle.md: the coarsest
#: step for which halving it changes braking distance, the seat's a_v on a class-B road and the
#: peak quasi-static LTR in the S-curve by less than 2 % (0.1 %, 1.1 %, 1.3 %).
DEFAULT_PHYSICS_HZ = 240


def _row(k: int, doc: str) -> property:
    return property(lambda self: self.record[k], doc=doc)


class TruckStep:
    """What one physics step produced: a read-only record (``_step.N_RECORD``, 6) over the six
    wheels (order of ``WHEELS``), one row per quantity, read through the properties below.

    One record array per step and views into it: a step costs no per-field copies.
    """

    __slots__ = ("drive_torque", "record", "time")

    def __init__(self, time: float, record: np.ndarray, drive_torque: np.ndarray):
        self.time = time  # [s]
        record.flags.writeable = False
        self.record = record
        self.drive_torque = drive_torque  # [N m] applied to each wheel (driveline, signed)

    fx = _row(_step.R_FX, "[N] longitudinal tire force, wheel frame")
    fy = _row(_step.R_FY, "[N] lateral tire force")
    fz = _row(_step.R_FZ, "[N] normal load")
    mz = _row(_step.R_MZ, "[N m] aligning torque")
    omega = _row(_step.R_OMEGA, "[rad/s] wheel spin")
    slip_ratio = _row(_step.R_SLIP, "[-] (omega r - v_x) / max(|v_x|, 0.1 m/s)")
    slip_angle = _row(_step.R_ALPHA, "[rad] atan2(v_y, |v_x|)")
    friction_torque = _row(_step.R_FRICTION, "[N m] brake + rolling resistance torque applied")
    theta = _row(_step.R_THETA, "[-] adhesion under each wheel")
    vx = _row(_step.R_VX, "[m/s] hub velocity along the wheel heading (road plane)")
    vy = _row(_step.R_VY, "[m/s] hub velocity to the left (road plane)")

    @property
    def contact(self) -> np.ndarray:
        """(6, 3) [m] contact points, world."""
        return self.record[_step.R_CX:_step.R_CZ + 1].T

    @property
    def locked(self) -> np.ndarray:
        """Wheels held still by their brakes this step."""
        return self.record[_step.R_HELD] > 0.5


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


def _as6(a) -> np.ndarray:
    if isinstance(a, np.ndarray) and a.shape == (6,) and a.dtype == np.float64:
        return a
    return np.full(6, float(a)) if np.ndim(a) == 0 else np.array(a, dtype=np.float64).reshape(6)


def _bump(table: np.ndarray, excess: np.ndarray) -> np.ndarray:
    """Bump-stop force [N] for a deflection ``excess`` [m] beyond the travel (table, then the
    last slope)."""
    x, f = table
    slope = (f[-1] - f[-2]) / (x[-1] - x[-2])
    inside = np.interp(excess, x, f)
    return np.where(excess > x[-1], f[-1] + slope * (excess - x[-1]), inside)


class Truck:
    """A 6x4 truck body in a PyBullet client, driven on ``ground``.

    ``tire_model``: ``"lugre"`` (distributed, default), ``"lugre_lumped"``, ``"magic_formula"``
    or ``"bullet"`` (Bullet's contact friction, the baseline). ``dt`` [s] is the physics step;
    the client's time step is set to it.
    """

    def __init__(
        self,
        client_id: int,
        ground,
        *,
        tire_model: str = "lugre",
        dt: float = 1.0 / DEFAULT_PHYSICS_HZ,
        params: TruckParams | None = None,
        wheel: WheelParams | None = None,
        n_elements: int = 16,
        urdf_path: str | None = None,
    ):
        if tire_model not in ALL_TIRE_MODELS:
            raise ValueError(f"tire_model must be one of {ALL_TIRE_MODELS}, got {tire_model!r}")
        self.dt = scalar_in_range("dt", dt, 1e-4, 0.02)
        self.cid = int(client_id)
        self.ground = ground
        self.tire_model = tire_model
        self.p = params or TruckParams.from_asset()
        self.wheel = wheel or WheelParams.from_asset()
        self.r0 = self.p.wheel_radius_unloaded  # [m]
        self.k_tire, self.c_tire = self.p.tire_vertical  # [N/m], [N s/m]
        self.fz_nominal = 35000.0  # [N] FNOMIN of the contact-length fit (truck.toml)
        self.time = 0.0

        cid = self.cid
        pb.setTimeStep(self.dt, physicsClientId=cid)
        path = urdf_path or urdf_file(self.p)
        self.body = pb.loadURDF(path, [0, 0, 0], physicsClientId=cid)
        self._index_links(path)
        self._com_offset = np.array(pb.getDynamicsInfo(self.body, -1, physicsClientId=cid)[3])
        n_joints = pb.getNumJoints(self.body, physicsClientId=cid)
        pb.setJointMotorControlArray(  # no default velocity motors: we apply every joint force
            self.body, list(range(n_joints)), pb.VELOCITY_CONTROL,
            forces=[0.0] * n_joints, physicsClientId=cid,
        )  # fmt: skip
        for link in range(-1, n_joints):  # Bullet's default 0.04 1/s velocity damping: none here
            pb.changeDynamics(
                self.body,
                link,
                linearDamping=0.0,
                angularDamping=0.0,
                jointDamping=0.0,
                physicsClientId=cid,
            )
        self._build_suspension()
        self._steer = 0.0  # [rad] bicycle steering angle after the rate limit
        self._ackermann = (0.0, 0.0, 0.0)  # (bicycle angle, left, right) [rad] last computed
        self._half_track_over_wheelbase = self.p.track / (
            2.0 * (self.p.axle_x[0] - self.p.tandem_x)
        )
        self._spin_angle = np.zeros(6)  # [rad] for display
        if tire_model == "bullet":
            self._setup_bullet_tires()
            self.wheels = None
        else:
            for link in self._wheel_idx:  # our tires: the wheels never touch anything
                pb.setCollisionFilterGroupMask(self.body, link, 0, 0, physicsClientId=cid)
            kwargs = {"n_elements": n_elements} if tire_model == "lugre" else {}
            self.wheels = WheelSet(make_tire_model(tire_model, 6, **kwargs), self.wheel)
        self._geom = np.zeros((17, 6))  # per-step contact geometry (see _contact.py)
        qa1, qa2 = self.p.contact_length
        static_patch = 2.0 * self.r0 * (qa2 + qa1)  # [m] MF 5.2 length at F_z = FNOMIN
        self._envelope_offsets = (
            static_patch * (np.arange(_ENVELOPE_POINTS) + 0.5) / (_ENVELOPE_POINTS)
            - 0.5 * static_patch
        )  # [m] midpoints of equal parts of the patch
        self._inertia = np.full(6, self.wheel.spin_inertia)  # [kg m^2]
        self._env_x = np.zeros(6 * _ENVELOPE_POINTS)  # [m] sample points, reused every step
        self._env_y = np.zeros(6 * _ENVELOPE_POINTS)
        self._force = np.zeros((6, 3))
        self._torque = np.zeros((6, 3))
        self._fused = self._fused_arguments()
        self._carrier_links = list(dict.fromkeys(self._carrier_idx))  # knuckles, bogie
        self._state_links = [*self._carrier_links, self._links["cab"]]
        self._state = None  # the multibody's state after the last step (``state()``)

    # ------------------------------------------------------------------ set-up
    def _index_links(self, path: str) -> None:
        cid = self.cid
        links = {"chassis": -1}
        joints = {}
        for j in range(pb.getNumJoints(self.body, physicsClientId=cid)):
            info = pb.getJointInfo(self.body, j, physicsClientId=cid)
            joints[info[1].decode()] = j
            links[info[12].decode()] = j
        missing = [n for n in REQUIRED_LINKS if n not in links]
        missing += [n for n in (*SUSPENSION_JOINTS, *STEER_JOINTS, *SPIN_JOINTS) if n not in joints]
        if missing:
            pb.removeBody(self.body, physicsClientId=cid)
            raise ValueError(f"URDF {path} lacks required links/joints: {missing}")
        self._links, self._joints = links, joints
        self._wheel_idx = [links[n] for n in WHEEL_LINKS]
        self._carrier_idx = [links[n] for n in CARRIER_LINKS]
        self._susp_idx = [joints[n] for n in SUSPENSION_JOINTS]
        self._steer_idx = [joints[n] for n in STEER_JOINTS]
        self._joint_idx = self._susp_idx + self._steer_idx  # joints we apply forces to
        self._spin_idx = [joints[n] for n in SPIN_JOINTS]

    def _mass(self, link: int) -> float:
        return float(pb.getDynamicsInfo(self.body, link, physicsClientId=self.cid)[0])

    def _com(self, link: int) -> np.ndarray:
        if link == -1:
            return np.array(
                pb.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)[0]
            )
        state = pb.getLinkState(self.body, link, computeForwardKinematics=1,
                                physicsClientId=self.cid)  # fmt: skip
        return np.array(state[0])

    def _subtree(self, root: int) -> list[int]:
        children = {}
        for j in range(pb.getNumJoints(self.body, physicsClientId=self.cid)):
            parent = pb.getJointInfo(self.body, j, physicsClientId=self.cid)[16]
            children.setdefault(parent, []).append(j)
        out, todo = [], [root]
        while todo:
            k = todo.pop()
            out.append(k)
            todo.extend(children.get(k, []))
        return out

    def _build_suspension(self) -> None:
        """Spring and damper elements as rows of a constant Jacobian over the 8 joints.

        Each element's compression is ``J @ q`` (small angles); its force F (compression
        positive) acts on the joints as ``Q = -J.T @ F``. Preloads come from static equilibrium
        of the loaded multibody with every joint at zero.
        """
        p = self.p
        j = self._joints
        # static loads: sprung body = everything not below a suspension heave joint
        lower = set()
        for name in ("front_heave", "rear_heave"):
            lower.update(self._subtree(j[name]))
        cab = set(self._subtree(j["cab_heave"]))
        upper = [-1] + [
            k for k in range(pb.getNumJoints(self.body, physicsClientId=self.cid)) if k not in lower
        ]
        m_up = sum(self._mass(k) for k in upper)
        x_up = sum(self._mass(k) * self._com(k)[0] for k in upper) / m_up
        x_f = p.axle_x[0]
        x_r = p.tandem_x
        load_f = m_up * G * (x_up - x_r) / (x_f - x_r)  # [N] on the front springs
        load_r = m_up * G - load_f  # [N] on the tandem springs
        load_cab = sum(self._mass(k) for k in cab) * G  # [N] on the cab mounts
        self.sprung_mass = m_up  # [kg]
        self.unsprung_mass = {
            "front": sum(self._mass(k) for k in self._subtree(j["front_heave"])),
            "rear": sum(self._mass(k) for k in self._subtree(j["rear_heave"])),
        }
        a, b = p.cab_mounts
        rows_s, k_s, pre_s, travel_s = [], [], [], []
        rows_d, c_d, deg_c, deg_e = [], [], [], []
        for sx in (1.0, -1.0):  # cab mounts: the cab is above its joints (compression = -e)
            for sy in (1.0, -1.0):
                row = np.zeros(8)
                row[[_CAB_HEAVE, _CAB_PITCH, _CAB_ROLL]] = (-1.0, sx * a, -sy * b)
                rows_s.append(row)
                k_s.append(p.cab_mount_stiffness)
                pre_s.append(load_cab / 4)
                travel_s.append(p.cab_travel)
                rows_d.append(row)
                c_d.append(p.cab_mount_damping)
                deg_c.append(0.0)
                deg_e.append(0.0)
        axles = (
            (_F_HEAVE, _F_ROLL, p.front_spring, p.front_damper, load_f),
            (_R_HEAVE, _R_ROLL, p.rear_spring, p.rear_damper, load_r),
        )
        for heave, roll, (k, y_s), (c, y_d, dc, de), load in axles:
            for sy in (1.0, -1.0):
                row = np.zeros(8)
                row[[heave, roll]] = (1.0, sy * y_s)
                rows_s.append(row)
                k_s.append(k)
                pre_s.append(load / 2)
                travel_s.append(p.suspension_travel)
                row = np.zeros(8)
                row[[heave, roll]] = (1.0, sy * y_d)
                rows_d.append(row)
                c_d.append(c)
                deg_c.append(dc)
                deg_e.append(de)
        self._js = np.array(rows_s)
        self._ks = np.array(k_s)
        self._pre = np.array(pre_s)
        self._travel = np.array(travel_s)
        self._jd = np.array(rows_d)
        self._cd = np.array(c_d)
        self._deg_c = np.array(deg_c)
        self._deg_e = np.array(deg_e)
        self._bump_table = np.array(p.bump_stop).reshape(2, 10)
        n_joints = pb.getNumJoints(self.body, physicsClientId=self.cid)
        mass = np.array(pb.calculateMassMatrix(self.body, [0.0] * n_joints,
                                               physicsClientId=self.cid))  # fmt: skip
        dof = [6 + k for k in self._susp_idx]  # floating base first, then one DOF per joint
        m_inv_all = np.linalg.inv(mass)
        m_inv = m_inv_all[np.ix_(dof, dof)]
        # [1/(kg m^2)] the knuckles' response to their own steering torque (steer_servo)
        self._w_steer = np.array([m_inv_all[6 + k, 6 + k] for k in self._steer_idx])
        self._w_damp = self._jd @ m_inv @ self._jd.T  # [1/kg] dampers' inverse mass matrix
        self._eye_d = np.eye(len(self._cd))
        self.design_wheel_load = np.array(
            [p.static_wheel_load(0)] * 2 + [p.static_wheel_load(1)] * 4
        )  # [N]

    def _setup_bullet_tires(self) -> None:
        """Baseline: Bullet's friction and compliant contact on cylinder wheels."""
        for link in self._wheel_idx:
            pb.changeDynamics(
                self.body, link,
                lateralFriction=0.8,  # mu of dry asphalt for the truck tire (Pac2002 PDX1 0.78)
                rollingFriction=self.wheel.rolling_resistance * self.r0,
                spinningFriction=0.0,
                contactStiffness=self.k_tire, contactDamping=self.c_tire,
                physicsClientId=self.cid,
            )  # fmt: skip

    def set_ground(self, ground) -> None:
        """Drive on another ground from now on (a new road for the next episode): the body,
        tire states, driveline and brakes stay; the compiled step's road tables follow."""
        if not callable(getattr(ground, "contact", None)):
            raise ValueError(f"ground must have a contact(x, y) method, got {ground!r}")
        self.ground = ground  # (the 'bullet' tires touch the terrain body in the client)
        self._fused = self._fused_arguments()

    def _fused_arguments(self) -> dict | None:
        """The constant arguments of the one-call step (``_step.tire_step``), or None where it
        does not apply: another tire model, the numpy backend, or a ground without a compiled
        contact query (any object with ``contact(x, y)`` still works through the general path).
        """
        from truckgym.envs.roads import Road

        ws = self.wheels
        if ws is None or ws.backend != "numba" or self.tire_model != "lugre":
            return None
        if isinstance(self.ground, Road):
            from truckgym.envs.roads._fast import tables

            ground = (_step.GROUND_ROAD, *tables(self.ground))
        elif isinstance(self.ground, PlaneGround):
            empty2, empty1 = np.zeros((0, 9)), np.zeros(0)
            ground = (
                _step.GROUND_PLANE, empty2, empty1, np.zeros(0, np.int64), empty1,
                np.zeros((0, 5)), np.zeros((0, 4)), np.zeros((0, 5)), empty1, np.zeros((0, 5)),
                np.array([self.ground.grade, self.ground.theta]),
            )  # fmt: skip
        else:
            return None
        p = self.p
        par = np.zeros(_step.N_PARAMS)
        par[_step.P_DT], par[_step.P_R0] = self.dt, self.r0
        par[_step.P_KT], par[_step.P_CT] = self.k_tire, self.c_tire
        par[_step.P_FZN] = self.fz_nominal
        par[_step.P_QA1], par[_step.P_QA2] = p.contact_length
        par[_step.P_RR] = self.wheel.rolling_resistance
        par[_step.P_PITCH_DAMP] = p.bogie_pitch_damping
        par[_step.P_PITCH_TRAVEL] = p.bogie_pitch_travel
        par[_step.P_HALF_SPREAD] = p.tandem_half_spread
        par[_step.P_W_STEER_L], par[_step.P_W_STEER_R] = self._w_steer
        par[_step.P_SERVO_OMEGA] = 2.0 * math.pi * p.steer_servo[0]
        par[_step.P_SERVO_ZETA] = p.steer_servo[1]
        par[_step.P_SPIN_INERTIA] = self.wheel.spin_inertia
        suspension = (
            self._js, self._ks, self._pre, self._travel, self._jd, self._cd, self._deg_c,
            self._deg_e, self._w_damp, np.ascontiguousarray(self._bump_table[0]),
            np.ascontiguousarray(self._bump_table[1]), _R_PITCH,
        )  # fmt: skip
        links = list(dict.fromkeys(self._carrier_idx))  # knuckle_fl, knuckle_fr, bogie
        carrier = np.array([links.index(k) for k in self._carrier_idx], dtype=np.int64)
        offset = self._wheel_offsets(links, carrier)
        wrench, gen = np.zeros((len(links), 9)), np.zeros(len(self._joint_idx))
        constants = (
            *ground, self._envelope_offsets, par, ws.n_iter, *ws._fast, *suspension, carrier,
            offset, self._env_x, self._env_y, self._geom, wrench, gen,
        )  # fmt: skip
        return {"constants": constants, "carrier_links": links, "wrench": wrench, "gen": gen}

    def _wheel_offsets(self, links: list[int], carrier: np.ndarray) -> np.ndarray:
        """Each wheel centre in its carrier's centre-of-mass frame [m] (6, 3).

        A wheel turns only about its spin axis, the carrier's y axis through its centre, so
        the centre moves with the carrier: reading three carriers instead of six wheels from
        PyBullet gives the same hub positions, velocities and spin axes for half the data.
        """
        cid = self.cid
        wheels = pb.getLinkStates(self.body, self._wheel_idx, computeForwardKinematics=1,
                                  physicsClientId=cid)  # fmt: skip
        carriers = pb.getLinkStates(self.body, links, computeForwardKinematics=1,
                                    physicsClientId=cid)  # fmt: skip
        offset = np.zeros((6, 3))
        for i, c in enumerate(carrier):
            rot = rotation_matrix(carriers[c][1])
            offset[i] = rot.T @ (np.array(wheels[i][0]) - np.array(carriers[c][0]))
        return offset

    # ------------------------------------------------------------------ pose
    def reset(self, position, yaw: float, speed: float = 0.0, pitch: float = 0.0) -> None:
        """Put the chassis reference (front axle centre, on the ground) at ``position`` [m] with
        ``yaw`` [rad] and ``pitch`` [rad, nose down positive on a downhill], all suspension
        joints at design height, rolling at ``speed`` [m/s]."""
        position = finite_array("position", position)
        if position.shape != (3,):
            raise ValueError(f"position must be (x, y, z), got shape {position.shape}")
        yaw = scalar_in_range("yaw", yaw)
        speed = scalar_in_range("speed", speed, 0.0, 60.0)
        pitch = scalar_in_range("pitch", pitch, -0.3, 0.3)
        cid = self.cid
        quat = pb.getQuaternionFromEuler([0.0, pitch, yaw], physicsClientId=cid)
        rot = rotation_matrix(quat)
        pb.resetBasePositionAndOrientation(
            self.body, (position + rot @ self._com_offset).tolist(), quat, physicsClientId=cid
        )
        forward = rot[:, 0]
        pb.resetBaseVelocity(self.body, (speed * forward).tolist(), [0, 0, 0], physicsClientId=cid)
        for j in range(pb.getNumJoints(self.body, physicsClientId=cid)):
            pb.resetJointState(self.body, j, 0.0, 0.0, physicsClientId=cid)
        self._steer = 0.0
        self._spin_angle[:] = 0.0
        self._state = None
        self.time = 0.0
        r_e = self.r0 - self.design_wheel_load / self.k_tire / 3.0
        if self.wheels is not None:
            self.wheels.reset(omega=speed / r_e)
        else:
            for k, link in enumerate(self._spin_idx):
                pb.resetJointState(self.body, link, 0.0, speed / r_e[k], physicsClientId=cid)

    # ------------------------------------------------------------------ per step
    def _suspension(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Joint forces of the suspension (``_contact.suspension_forces``).

        The Kraz axle dampers act on light axles: c dt w ~ 1 at 240 Hz (w from the dampers'
        inverse mass matrix W = J M^-1 J^T, taken from the multibody's own mass matrix), so an
        explicit damper force is wrong by tens of per cent. The dampers are integrated with the
        trapezoidal rule: (I + dt/2 C W) F = C zd, second order, and close to the exact decay
        (factor (1 - x/2)/(1 + x/2) = 0.29 against exp(-x) = 0.33 at x = c w dt = 1.1), where
        backward Euler gives 0.48 and made the cab's a_w depend on the step by 5 %.
        """
        p = self.p
        return suspension_forces(
            q, qd, self._js, self._ks, self._pre, self._travel, self._jd, self._cd,
            self._deg_c, self._deg_e, self._w_damp, self.dt, self._bump_table[0],
            self._bump_table[1], _R_PITCH, p.bogie_pitch_damping, p.bogie_pitch_travel,
            p.tandem_half_spread,
        )  # fmt: skip

    def _suspension_reference(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The same law in numpy (the test oracle of the compiled kernel)."""
        z = self._js @ q  # [m] compression of each spring
        excess = np.abs(z) - self._travel
        bump = np.where(excess > 0, np.sign(z) * _bump(self._bump_table, excess), 0.0)
        f_spring = self._pre + self._ks * z + bump
        zd = self._jd @ qd  # [m/s] compression rate of each damper
        deg = np.where(zd > 0, self._deg_c, self._deg_e)
        c = self._cd / (1.0 + deg * np.abs(zd))  # [N s/m] degressive (Kraz / ADAMS model)
        f_damp = np.linalg.solve(self._eye_d + 0.5 * self.dt * c[:, None] * self._w_damp, c * zd)
        gen = -(self._js.T @ f_spring) - self._jd.T @ f_damp
        p = self.p
        theta, omega = q[_R_PITCH], qd[_R_PITCH]
        d = p.tandem_half_spread
        over = abs(theta) - p.bogie_pitch_travel
        stop = d * float(_bump(self._bump_table, np.array(over * d))) if over > 0 else 0.0
        gen[_R_PITCH] += -p.bogie_pitch_damping * omega - np.sign(theta) * stop
        return gen

    def _kingpin_moments(self, flat: np.ndarray) -> tuple[float, float]:
        """The front tires' moments [N m] about their kingpins (knuckle z axes through the
        wheel centres), from the wrenches of the last ``_apply_tires``."""
        out = []
        for i in range(2):
            c = flat[S_CARRIERS + 13 * i:S_CARRIERS + 13 * (i + 1)]
            axis = rotation_matrix(c[3:7])[:, 2]
            arm = self._geom[0:3, i] - self._wheel_centre[i]
            moment = np.cross(arm, self._force[i]) + self._torque[i]
            out.append(float(moment @ axis))
        return out[0], out[1]

    def _steer_torques(self, q, qd, left: float, right: float) -> tuple[float, float]:
        """The steering actuator's torques [N m] on the two knuckles (``_step.steer_servo``)."""
        omega_s, zeta = 2.0 * math.pi * self.p.steer_servo[0], self.p.steer_servo[1]
        n = _N_SUSP
        return (
            _step.steer_servo(q[n], qd[n], left, self._w_steer[0], omega_s, zeta, self.dt),
            _step.steer_servo(q[n + 1], qd[n + 1], right, self._w_steer[1], omega_s, zeta,
                              self.dt),
        )  # fmt: skip

    @staticmethod
    def _check_torques(drive: np.ndarray, brake: np.ndarray) -> None:
        if not (math.isfinite(drive.sum()) and math.isfinite(brake.sum())):
            raise ValueError("drive_torque and brake_torque must be finite")
        if brake.min() < 0:
            raise ValueError(f"brake_torque must be >= 0 (a friction capacity), got {brake}")

    def _steering(self, steer_cmd: float) -> tuple[float, float]:
        """Knuckle targets (left, right) [rad]: the command through the actuator's rate limit
        and travel (the steering's own limits, not an input check), then Ackermann."""
        cmd = float(steer_cmd)
        if not math.isfinite(cmd):
            raise ValueError(f"steer must be finite, got {steer_cmd!r}")
        p = self.p
        cmd = min(max(cmd, -p.max_steer), p.max_steer)
        step = p.steer_rate * self.dt
        self._steer += min(max(cmd - self._steer, -step), step)
        delta = self._steer
        if delta == self._ackermann[0]:  # held steering: the same targets
            return self._ackermann[1], self._ackermann[2]
        if abs(delta) < 1e-9:
            left = right = 0.0
        else:
            # Ackermann: cot(delta_l) = cot(delta) - T/(2W) for a left turn (delta > 0)
            cot = 1.0 / math.tan(delta)
            half = self._half_track_over_wheelbase
            left, right = math.atan(1.0 / (cot - half)), math.atan(1.0 / (cot + half))
        self._ackermann = (delta, left, right)
        return left, right

    def step(
        self, drive_torque, brake_torque, steer: float = 0.0, extra_inertia=None,
        chassis_force=None,
    ) -> TruckStep:
        """Advance one physics step with wheel torques [N m] (arrays of 6: signed drive,
        brake friction capacity >= 0), the bicycle steering command [rad], extra spin
        inertia per wheel [kg m^2] (the driveline's reflected inertia) and an external force
        on the chassis CG [N, chassis axes: x forward, y left, z up] (aerodynamic drag)."""
        cid, body = self.cid, self.body
        drive = _as6(drive_torque)
        brake = _as6(brake_torque)

        left, right = self._steering(steer)
        out = None
        if self._fused is not None:
            out = self._fused_step(drive, brake, extra_inertia, left, right)
        if out is None:  # the general path: step by step, any ground and tire model
            self._check_torques(drive, brake)
            flat = self.state()
            q, qd = flat[S_Q:S_QD], flat[S_QD:]
            if self.wheels is None:
                out = self._step_bullet_tires(drive, brake)
                kingpin = (0.0, 0.0)  # Bullet's contact forces are not known before its step
            else:
                out = self._apply_tires(drive, brake, extra_inertia)
                kingpin = self._kingpin_moments(flat)
            servo = self._steer_torques(q, qd, left, right)
            gen = [*self._suspension(q[:_N_SUSP], qd[:_N_SUSP]).tolist(),
                   servo[0] - kingpin[0], servo[1] - kingpin[1]]  # fmt: skip
            pb.setJointMotorControlArray(
                body, self._joint_idx, pb.TORQUE_CONTROL, forces=gen, physicsClientId=cid
            )
        if chassis_force is not None:  # the base's link frame is its inertial frame (at the CG)
            pb.applyExternalForce(body, -1, chassis_force, _ORIGIN, pb.LINK_FRAME,
                                  physicsClientId=cid)  # fmt: skip
        pb.stepSimulation(physicsClientId=cid)
        self._state = self._read_state()
        self.time += self.dt
        return out

    def state(self) -> np.ndarray:
        """The multibody's state after the last step, read once per step (see ``S_*``): chassis
        CG position [m], quaternion, velocity [m/s], angular velocity [rad/s]; the same 13 for
        each wheel carrier and the cab (centre of mass, world); the suspension joints' positions
        and rates. Read-only: the next step replaces it."""
        if self._state is None:
            self._state = self._read_state()
        return self._state

    def _read_state(self) -> np.ndarray:
        cid, body = self.cid, self.body
        com, quat = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
        vel, ang = pb.getBaseVelocity(body, physicsClientId=cid)
        # computeForwardKinematics: without it PyBullet returns the link poses cached *before*
        # the last step's position update (one step old, v dt = 5.6 cm at 60 km/h and 300 Hz)
        links = pb.getLinkStates(body, self._state_links, computeLinkVelocity=1,
                                 computeForwardKinematics=1, physicsClientId=cid)  # fmt: skip
        js = pb.getJointStates(body, self._joint_idx, physicsClientId=cid)
        c0, c1, c2, cab = links
        flat = np.fromiter(
            [*com, *quat, *vel, *ang,
             *c0[0], *c0[1], *c0[6], *c0[7], *c1[0], *c1[1], *c1[6], *c1[7],
             *c2[0], *c2[1], *c2[6], *c2[7], *cab[0], *cab[1], *cab[6], *cab[7],
             *[j[0] for j in js], *[j[1] for j in js]],
            dtype=np.float64, count=_S_SIZE,
        )  # fmt: skip
        flat.flags.writeable = False
        return flat

    def _fused_step(self, drive, brake, extra_inertia, left, right) -> TruckStep | None:
        """Suspension and tires in one compiled call (``_step.tire_step``); None (nothing
        integrated) when the road query needs the general path (a wheel off the corridor)."""
        cid, body, f = self.cid, self.body, self._fused
        flat = self._state if self._state is not None else self.state()
        extra = _ZERO6 if extra_inertia is None else _as6(extra_inertia)
        ws = self.wheels
        rec = np.empty((_step.N_RECORD, 6))
        status = _step.tire_step(
            flat, left, right, drive, brake, extra, ws.omega, ws.model.z, self._spin_angle, rec,
            *f["constants"],
        )  # fmt: skip
        if status != 0:
            if status == _step.STATUS_BAD_TORQUE:
                self._check_torques(drive, brake)
            return None
        wrench, gen = f["wrench"], f["gen"]
        pb.setJointMotorControlArray(
            body, self._joint_idx, pb.TORQUE_CONTROL, forces=gen.tolist(), physicsClientId=cid
        )
        world = pb.WORLD_FRAME
        rows = wrench.tolist()
        for link_index, w in zip(f["carrier_links"], rows, strict=True):
            pb.applyExternalForce(body, link_index, w[0:3], w[3:6], world, physicsClientId=cid)
            pb.applyExternalTorque(body, link_index, w[6:9], world, physicsClientId=cid)
        return TruckStep(self.time + self.dt, rec, drive)

    def _apply_tires(self, drive, brake, extra_inertia) -> TruckStep:
        cid, body = self.cid, self.body
        states = pb.getLinkStates(body, self._wheel_idx, computeLinkVelocity=1,
                                  computeForwardKinematics=1, physicsClientId=cid)  # fmt: skip
        flat = np.array([(*st[0], *st[1], *st[6]) for st in states])  # one conversion, (6, 10)
        centre = np.ascontiguousarray(flat[:, 0:3])  # [m] wheel centres
        self._wheel_centre = centre
        quat = np.ascontiguousarray(flat[:, 3:7])
        vel = np.ascontiguousarray(flat[:, 7:10])  # [m/s] hub velocities
        zg, normal, theta = self._enveloped_road(centre, quat)
        geom = self._geom
        qa1, qa2 = self.p.contact_length
        wheel_contact(
            centre, quat, vel, np.ascontiguousarray(zg, dtype=float),
            np.ascontiguousarray(normal, dtype=float), self.r0, self.k_tire, self.c_tire,
            self.fz_nominal, qa1, qa2, geom,
        )  # fmt: skip
        fz = geom[9].copy()
        if extra_inertia is None:
            inertia = self._inertia
        else:
            inertia = self.wheel.spin_inertia + np.asarray(extra_inertia, dtype=float)
        theta = np.asarray(theta, dtype=float)
        ws = self.wheels
        if ws.backend == "numba":
            out = ws.step_compiled(
                self.dt, geom[12], geom[13], fz, geom[10], drive, brake, theta, geom[11], inertia
            )
            fx, fy, mz, friction, held = out[0], out[1], out[2], out[3], out[4]
            omega = ws.omega.copy()
            slip = (omega * geom[11] - geom[12]) / np.maximum(np.abs(geom[12]), 0.1)
            slip_angle = np.arctan2(geom[13], np.abs(geom[12]))
        else:
            res = ws.step(
                self.dt, geom[12], geom[13], fz, geom[10], drive, brake, theta,
                radius=geom[11], check=False, inertia=inertia,
            )  # fmt: skip
            fx, fy, mz, friction = res.fx, res.fy, res.mz, res.friction_torque
            omega, slip, slip_angle = res.omega, res.slip_ratio, res.slip_angle
            held = res.locked
        force, torque = self._force, self._torque
        tire_wrench(geom, fx, fy, mz, force, torque)
        contact = geom[0:3].T.copy()
        forces, torques, points = force.tolist(), torque.tolist(), contact.tolist()
        world = pb.WORLD_FRAME
        for k, link in enumerate(self._carrier_idx):
            pb.applyExternalForce(body, link, forces[k], points[k], world, physicsClientId=cid)
            pb.applyExternalTorque(body, link, torques[k], world, physicsClientId=cid)
        self._spin_angle = (self._spin_angle + omega * self.dt) % (2 * np.pi)
        rec = np.empty((_step.N_RECORD, 6))
        rec[_step.R_FX], rec[_step.R_FY], rec[_step.R_FZ], rec[_step.R_MZ] = fx, fy, fz, mz
        rec[_step.R_OMEGA], rec[_step.R_SLIP], rec[_step.R_ALPHA] = omega, slip, slip_angle
        rec[_step.R_FRICTION], rec[_step.R_THETA] = friction, theta
        rec[_step.R_VX], rec[_step.R_VY] = geom[12], geom[13]
        rec[_step.R_CX:_step.R_CZ + 1] = geom[0:3]
        rec[_step.R_HELD] = held
        return TruckStep(self.time + self.dt, rec, drive)

    def _enveloped_road(self, centre: np.ndarray, quat: np.ndarray):
        """Road height, normal and adhesion under each wheel, averaged over the patch length.

        A tire envelopes road wavelengths shorter than its contact patch; a point follower on
        the piecewise-linear ISO 8608 profile would instead feed every sample kink into the
        axle as a velocity jump, and the cab's weighted acceleration would then depend on the
        physics step. Averaging the surface at ``_ENVELOPE_POINTS`` points spread over the
        static patch length along the wheel heading (uniform pressure) removes that.
        """
        envelope_points(centre, quat, self._envelope_offsets, self._env_x, self._env_y)
        z, n, th = self.ground.contact(self._env_x, self._env_y)
        zg, ng, tg = np.empty(6), np.empty((6, 3)), np.empty(6)
        envelope_average(
            np.ascontiguousarray(z, dtype=float), np.ascontiguousarray(n, dtype=float),
            np.ascontiguousarray(th, dtype=float), len(self._envelope_offsets), zg, ng, tg,
        )  # fmt: skip
        return zg, ng, tg

    def _step_bullet_tires(self, drive, brake) -> TruckStep:
        cid, body = self.cid, self.body
        spin = pb.getJointStates(body, self._spin_idx, physicsClientId=cid)
        omega = np.array([s[1] for s in spin])
        # brake: a velocity motor towards zero spin with the brake's friction capacity
        cap = brake + self.wheel.rolling_resistance * self.design_wheel_load * self.r0
        pb.setJointMotorControlArray(
            body, self._spin_idx, pb.VELOCITY_CONTROL, targetVelocities=[0.0] * 6,
            forces=cap.tolist(), physicsClientId=cid,
        )  # fmt: skip
        states = pb.getLinkStates(body, self._wheel_idx, computeForwardKinematics=1,
                                  physicsClientId=cid)  # fmt: skip
        for k in range(6):
            if drive[k] != 0.0:
                quat = states[k][1]
                rot = rotation_matrix(quat)
                pb.applyExternalTorque(
                    body,
                    self._wheel_idx[k],
                    (drive[k] * rot[:, 1]).tolist(),
                    pb.WORLD_FRAME,
                    physicsClientId=cid,
                )
        rec = np.zeros((_step.N_RECORD, 6))  # Bullet's contact: only loads and spin are known
        for pt in pb.getContactPoints(bodyA=body, physicsClientId=cid):
            if pt[3] in self._wheel_idx:
                rec[_step.R_FZ, self._wheel_idx.index(pt[3])] += pt[9]
        rec[_step.R_OMEGA], rec[_step.R_FRICTION], rec[_step.R_THETA] = omega, cap, 1.0
        return TruckStep(self.time + self.dt, rec, drive)

    # ------------------------------------------------------------------ observation
    def base_state(self):
        """Chassis reference position [m], orientation (quaternion), velocity [m/s],
        angular velocity [rad/s] (world frame) and the chassis rotation matrix."""
        flat = self.state()
        quat = flat[3:7].copy()
        rot = rotation_matrix(quat)
        ref = flat[0:3] - rot @ self._com_offset
        return ref, quat, flat[7:10].copy(), flat[10:13].copy(), rot

    def sync_visual_wheels(self) -> None:
        """Rotate the display wheels to the integrated spin (call before rendering).

        Only the angle: the display wheels stay without spin velocity in PyBullet, so that
        rendering adds no gyroscopic moments, and a rendered run is the run without rendering
        to rounding (the wheels are axisymmetric, so their angle changes nothing but the
        rounding of Bullet's mass matrix: 3e-7 in the observation after 15 env steps, tested)."""
        if self.wheels is None:
            return
        for k, joint in enumerate(self._spin_idx):
            pb.resetJointState(
                self.body, joint, float(self._spin_angle[k]), 0.0, physicsClientId=self.cid
            )
        self._state = None  # the wheel links' orientations changed

    def remove(self) -> None:
        pb.removeBody(self.body, physicsClientId=self.cid)
