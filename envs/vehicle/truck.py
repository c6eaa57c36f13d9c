"""The truck body in PyBullet, with our tires.

PyBullet integrates the multibody (a layout of ``layout.py``; the 6x4 rigid truck: chassis with
the payload, suspended cab, solid front axle with steering knuckles, balanced tandem bogie, six
wheels, from ``urdf.py``). Everything at the tires is ours: each physics step, for all wheels
at once,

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
with Bullet's friction and compliant contact, and drive and brake act on the spin joints. The
three ways through a step are the backends of ``contact.py``; the suspension's joint forces are
``suspension.py``'s, the steering ``steering.py``'s. Every PyBullet call names its
``physicsClientId``.
"""

from __future__ import annotations

import struct

import numpy as np
import pybullet as pb

from truckgym.envs.tires import (
    TIRE_MODELS,
    WheelParams,
    WheelSet,
    make_tire_model,
    tire_model_names,
)
from truckgym.envs.validation import finite_array, scalar_in_range
from truckgym.envs.vehicle import _record
from truckgym.envs.vehicle.body_index import BodyIndex
from truckgym.envs.vehicle.contact import (
    BulletContact,
    FusedContact,
    GeneralContact,
    TireRecord,
    rotation_matrix,
)
from truckgym.envs.vehicle.layout import RIGID_6X4, layout
from truckgym.envs.vehicle.params import G, TruckParams
from truckgym.envs.vehicle.steering import Steering
from truckgym.envs.vehicle.suspension import Suspension, assemble, lever_loads, supports
from truckgym.envs.vehicle.urdf import urdf_file

ALL_TIRE_MODELS = (*TIRE_MODELS, "bullet")
_F64 = np.dtype(np.float64)
#: the default layout's names (the rigid 6x4 truck), for callers that index its wheels
WHEEL_LINKS = RIGID_6X4.wheel_links
DRIVEN = np.array([False, False, True, True, True, True])  # 6x4: the tandem drives
TruckStep = TireRecord  # the record of one step (kept name)
_ORIGIN = (0.0, 0.0, 0.0)
_LINK_FRAME = pb.LINK_FRAME
#: where the wheel carriers start in :meth:`Truck.state` (after the chassis' 13 values)
S_CARRIERS = _record.S_CARRIERS
_ENVELOPE_POINTS = 5  # road samples averaged under each patch (see contact.GeneralContact)
#: Default physics rate [Hz], chosen by the time-step study in docs/vehicle.md: the coarsest
#: step for which halving it changes braking distance, the seat's a_v on a class-B road and the
#: peak quasi-static LTR in the S-curve by less than 2 % (0.1 %, 1.1 %, 1.3 %).
DEFAULT_PHYSICS_HZ = 240


class Truck:
    """A truck body of ``layout`` in a PyBullet client, driven on ``ground``.

    ``tire_model``: ``"lugre"`` (distributed, default), ``"lugre_lumped"``, ``"magic_formula"``
    or ``"bullet"`` (Bullet's contact friction, the baseline). ``dt`` [s] is the physics step;
    the client's time step is set to it. ``params`` the body (default: the rigid truck's
    ``truck.toml``), ``wheel`` the wheel's spin parameters.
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
        layout_name: str | None = None,
    ):
        if tire_model != "bullet" and tire_model not in tire_model_names():
            raise ValueError(
                f"tire_model must be one of {(*tire_model_names(), 'bullet')}, got {tire_model!r}"
            )
        self.dt = scalar_in_range("dt", dt, 1e-4, 0.02)
        self.cid = int(client_id)
        self.ground = ground
        self.tire_model = tire_model
        self.p = params or TruckParams.from_asset()
        if layout_name is None:
            layout_name = "rigid_6x4" if isinstance(self.p, TruckParams) else "tractor_semitrailer"
        self.layout = lay = layout(layout_name)
        self.wheel = wheel or WheelParams.from_asset()
        self.r0 = self.p.wheel_radius_unloaded  # [m]
        self.k_tire, self.c_tire = self.p.tire_vertical  # [N/m], [N s/m]
        self.fz_nominal = 35000.0  # [N] FNOMIN of the contact-length fit (truck.toml)
        self.time = 0.0
        n = lay.n_wheels
        self._wheels_shape = (n,)  # (as_wheels)
        # per wheel position: a dual pair is one contact of two tires
        tires = np.repeat(np.array(self.p.tires_per_wheel, dtype=float), 2)
        if tires.shape != (n,):
            raise ValueError(f"params give {tires.shape[0]} wheels, layout {lay.name!r} has {n}")
        self.k_wheel = self.k_tire * tires  # [N/m]
        self.c_wheel = self.c_tire * tires  # [N s/m]
        # The contact-length fit's load: a single tire's is FNOMIN, where the LuGre delta0 was
        # identified. The brush's slip and cornering stiffness per unit load are delta0 L / 2,
        # so they grow with the patch length L(F_z); a dual pair's tires, each at half the
        # pair's load (13-17 kN), had 55-65 % of the identified stiffnesses (Pac2002: C_alpha/F_z
        # 6.1 there, against the LuGre's 3.2-3.7 and the steer tire's 5.3): the tractor
        # oversteered and diverged in yaw on a downgrade (docs/vehicle.md). A contact of
        # several tires is fitted at its static load instead: its patch is the identification's
        # at that load, and the stiffnesses per unit load are the identified ones there.
        self.fz_nominal_wheel = np.where(
            tires > 1.0, self.p.static_wheel_loads, self.fz_nominal * tires
        )  # [N]
        self.spin_inertia_wheel = self.wheel.spin_inertia * tires  # [kg m^2]

        cid = self.cid
        pb.setTimeStep(self.dt, physicsClientId=cid)
        path = urdf_path or urdf_file(self.p)
        self.body = pb.loadURDF(path, [0, 0, 0], physicsClientId=cid)
        self.index = BodyIndex.of(self.body, cid, lay, path)
        self._com_offset = np.array(pb.getDynamicsInfo(self.body, -1, physicsClientId=cid)[3])
        n_joints = pb.getNumJoints(self.body, physicsClientId=cid)
        pb.setJointMotorControlArray(  # no default velocity motors: we apply every joint force
            self.body,
            list(range(n_joints)),
            pb.VELOCITY_CONTROL,
            forces=[0.0] * n_joints,
            physicsClientId=cid,
        )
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
        p = self.p
        self.steering = Steering(
            p.max_steer, p.steer_rate, p.track, p.axle_x[0] - p.tandem_x, self.dt
        )
        self.spin_angle = np.zeros(n)  # [rad] for display
        # layout of state(): chassis, carriers, cab (13 each), q and qd of the forced joints
        self._state_links = [*self.index.carrier_links, self.index.links["cab"]]
        self._joint_idx = self.index.joint_idx
        self.s_cab = S_CARRIERS + 13 * len(self.index.carrier_links)
        self.s_q = self.s_cab + 13
        self.s_qd = self.s_q + len(self.index.joint_idx)
        self._s_size = self.s_qd + len(self.index.joint_idx)
        # the state's floats into one bytes object (native doubles: exact), viewed read-only
        self._pack_state = struct.Struct(f"{self._s_size}d").pack
        qa1, qa2 = self.p.contact_length
        static_patch = 2.0 * self.r0 * (qa2 + qa1)  # [m] MF 5.2 length at F_z = FNOMIN
        self.envelope_offsets = (
            static_patch * (np.arange(_ENVELOPE_POINTS) + 0.5) / (_ENVELOPE_POINTS)
            - 0.5 * static_patch
        )  # [m] midpoints of equal parts of the patch
        self._state = None  # the multibody's state after the last step (``state()``)
        if tire_model == "bullet":
            self.wheels = None
            self._general = BulletContact(self)
        else:
            for link in self.index.wheel_idx:  # our tires: the wheels never touch anything
                pb.setCollisionFilterGroupMask(self.body, link, 0, 0, physicsClientId=cid)
            kwargs = {"n_elements": n_elements} if tire_model == "lugre" else {}
            self.wheels = WheelSet(make_tire_model(tire_model, n, **kwargs), self.wheel)
            self._general = GeneralContact(self)
        self.fused = FusedContact.build(self)

    # ------------------------------------------------------------------ set-up
    def _mass(self, link: int) -> float:
        return float(pb.getDynamicsInfo(self.body, link, physicsClientId=self.cid)[0])

    def _com(self, link: int) -> np.ndarray:
        if link == -1:
            return np.array(
                pb.getBasePositionAndOrientation(self.body, physicsClientId=self.cid)[0]
            )
        state = pb.getLinkState(
            self.body, link, computeForwardKinematics=1, physicsClientId=self.cid
        )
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
        """The suspension's tables (``suspension.assemble``) with preloads from the static
        equilibrium of this loaded multibody with every joint at zero (its own link masses,
        the 1 kg joint links included), and the knuckles' servo weights."""
        p, lay, j = self.p, self.layout, self.index.joints
        cid = self.cid
        # static loads: sprung body = everything not below a suspension heave joint
        lower = set()
        for heave, _roll in lay.supports:
            lower.update(self._subtree(j[heave]))
        cab = set(self._subtree(j[lay.cab_joints[0]]))
        upper = [-1] + [
            k for k in range(pb.getNumJoints(self.body, physicsClientId=cid)) if k not in lower
        ]
        trailer = set(self._subtree(j[lay.articulation[0]])) if lay.articulation else set()
        upper = [k for k in upper if k not in trailer]
        m_up = sum(self._mass(k) for k in upper)
        x_up = sum(self._mass(k) * self._com(k)[0] for k in upper) / m_up
        spec = supports(p, lay)
        x_f, x_r = spec[0][2], spec[1][2]
        if not trailer:
            loads = lever_loads(m_up * G, x_up, x_f, x_r)  # [N] front springs, tandem springs
        else:
            loads = self._articulated_loads(m_up, x_up, spec, trailer, lower)
        load_cab = sum(self._mass(k) for k in cab) * G  # [N] on the cab mounts
        self.sprung_mass = m_up  # [kg]
        self.unsprung_mass = {
            heave.split("_")[0]: sum(self._mass(k) for k in self._subtree(j[heave]))
            for heave, _roll in lay.supports
        }
        n_joints = pb.getNumJoints(self.body, physicsClientId=cid)
        mass = np.array(pb.calculateMassMatrix(self.body, [0.0] * n_joints, physicsClientId=cid))
        dof = [6 + k for k in self.index.susp_idx]  # floating base first, then one per joint
        m_inv_all = np.linalg.inv(mass)
        m_inv = m_inv_all[np.ix_(dof, dof)]
        # [1/(kg m^2)] the knuckles' response to their own steering torque (steer_servo)
        self.w_steer = np.array([m_inv_all[6 + k, 6 + k] for k in self.index.steer_idx])
        self.suspension = Suspension(assemble(p, lay, loads, load_cab, m_inv), self.dt)
        self.design_wheel_load = p.static_wheel_loads  # [N] per wheel position

    def _articulated_loads(self, m_up, x_up, spec, trailer, lower) -> list[float]:
        """[N] static loads of the supports of a tractor-semitrailer: the trailer's sprung
        body on the kingpin and its axles (equal shares, moments about the kingpin), then the
        tractor's frame and cab plus the kingpin load on the steer axle and the tandem."""
        x_k = float(self._com(self.index.joints[self.layout.articulation[0]])[0])
        body = [k for k in trailer if k not in lower]
        m_t = sum(self._mass(k) for k in body)
        x_t = sum(self._mass(k) * self._com(k)[0] for k in body) / m_t
        arms = [x - x_k for (_, _, x, _, _) in spec[2:]]
        share = m_t * G * (x_t - x_k) / sum(arms)  # [N] on each trailer axle's springs
        kingpin = m_t * G - share * len(arms)  # [N]
        x_f, x_r = spec[0][2], spec[1][2]
        front = (m_up * G * (x_up - x_r) + kingpin * (x_k - x_r)) / (x_f - x_r)
        rear = m_up * G + kingpin - front
        return [front, rear, *(share,) * len(arms)]

    def articulation(self) -> float:
        """[rad] the fifth wheel's yaw: the trailer's heading relative to the tractor's,
        counter-clockwise positive (a steady left turn gives a negative angle: the trailer lags);
        0 for a rigid vehicle."""
        if not self.layout.articulation:
            return 0.0
        j = self.index.joints[self.layout.articulation[0]]
        return float(pb.getJointState(self.body, j, physicsClientId=self.cid)[0])

    def set_ground(self, ground) -> None:
        """Drive on another ground from now on (a new road for the next episode): the body,
        tire states, driveline and brakes stay; the compiled step's road tables follow."""
        if not callable(getattr(ground, "contact", None)):
            raise ValueError(f"ground must have a contact(x, y) method, got {ground!r}")
        self.ground = ground  # (the 'bullet' tires touch the terrain body in the client)
        self.fused = FusedContact.build(self)

    def wheel_offsets(self, links: list[int], carrier: np.ndarray) -> np.ndarray:
        """Each wheel centre in its carrier's centre-of-mass frame [m] (n, 3).

        A wheel turns only about its spin axis, the carrier's y axis through its centre, so
        the centre moves with the carrier: reading the carriers instead of the wheels from
        PyBullet gives the same hub positions, velocities and spin axes for less data.
        """
        cid = self.cid
        wheels = pb.getLinkStates(
            self.body, self.index.wheel_idx, computeForwardKinematics=1, physicsClientId=cid
        )
        carriers = pb.getLinkStates(
            self.body, links, computeForwardKinematics=1, physicsClientId=cid
        )
        offset = np.zeros((len(carrier), 3))
        for i, c in enumerate(carrier):
            rot = rotation_matrix(carriers[c][1])
            offset[i] = rot.T @ (np.array(wheels[i][0]) - np.array(carriers[c][0]))
        return offset

    def as_wheels(self, a) -> np.ndarray:
        """``a`` as one float64 value per wheel (a scalar is broadcast)."""
        if type(a) is np.ndarray and a.dtype is _F64 and a.shape == self._wheels_shape:
            return a
        n = self.layout.n_wheels
        return np.full(n, float(a)) if np.ndim(a) == 0 else np.array(a, dtype=np.float64).reshape(n)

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
        self.steering.reset()
        self.spin_angle[:] = 0.0
        self._state = None
        self.time = 0.0
        r_e = self.r0 - self.design_wheel_load / self.k_wheel / 3.0
        if self.wheels is not None:
            self.wheels.reset(omega=speed / r_e)
        else:
            for k, joint in enumerate(self.index.spin_idx):
                pb.resetJointState(self.body, joint, 0.0, speed / r_e[k], physicsClientId=cid)

    # ------------------------------------------------------------------ per step
    def step(
        self,
        drive_torque,
        brake_torque,
        steer: float = 0.0,
        extra_inertia=None,
        chassis_force=None,
    ) -> TireRecord:
        """Advance one physics step with wheel torques [N m] (one per wheel: signed drive,
        brake friction capacity >= 0), the bicycle steering command [rad], extra spin inertia
        per wheel [kg m^2] (the driveline's reflected inertia) and an external force on the
        chassis CG [N, chassis axes: x forward, y left, z up] (aerodynamic drag)."""
        cid = self.cid
        drive = self.as_wheels(drive_torque)
        brake = self.as_wheels(brake_torque)
        left, right = self.steering.targets(steer)
        fused = self.fused
        out = None if fused is None else fused.step(drive, brake, extra_inertia, left, right)
        if out is None:  # the general path: step by step, any ground and tire model
            out = self._general.step(drive, brake, extra_inertia, left, right)
        if chassis_force is not None:  # the base's link frame is its inertial frame (at the CG)
            pb.applyExternalForce(
                self.body, -1, chassis_force, _ORIGIN, _LINK_FRAME, physicsClientId=cid
            )
        pb.stepSimulation(physicsClientId=cid)
        self._state = self._read_state()
        self.time += self.dt
        return out

    def state(self) -> np.ndarray:
        """The multibody's state after the last step, read once per step: chassis CG position
        [m], quaternion, velocity [m/s], angular velocity [rad/s]; the same 13 for each wheel
        carrier (from ``S_CARRIERS``) and the cab (from ``s_cab``; centre of mass, world); the
        forced joints' positions (from ``s_q``) and rates (from ``s_qd``). Read-only: the next
        step replaces it."""
        if self._state is None:
            self._state = self._read_state()
        return self._state

    def _read_state(self) -> np.ndarray:
        cid, body = self.cid, self.body
        com, quat = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
        vel, ang = pb.getBaseVelocity(body, physicsClientId=cid)
        # computeForwardKinematics: without it PyBullet returns the link poses cached *before*
        # the last step's position update (one step old, v dt = 5.6 cm at 60 km/h and 300 Hz)
        links = pb.getLinkStates(
            body,
            self._state_links,
            computeLinkVelocity=1,
            computeForwardKinematics=1,
            physicsClientId=cid,
        )
        js = pb.getJointStates(body, self._joint_idx, physicsClientId=cid)
        # one list of floats, packed as native doubles into one bytes object and viewed as a
        # read-only array (the fastest of the ways measured: np.array of the list costs 2 us
        # more per step, in-place list extension beats itertools.chain into fromiter by 2 us)
        values = [*com, *quat, *vel, *ang]
        for pos, orn, _, _, _, _, lin, rot in links:
            values += pos
            values += orn
            values += lin
            values += rot
        q, qd, _, _ = zip(*js, strict=True)
        return np.frombuffer(self._pack_state(*values, *q, *qd))

    # ------------------------------------------------------------------ observation
    @property
    def base_com_offset(self) -> np.ndarray:
        """[m] the chassis CG from its reference point (front axle centre on the ground),
        chassis axes."""
        return self._com_offset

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
        for k, joint in enumerate(self.index.spin_idx):
            pb.resetJointState(
                self.body, joint, float(self.spin_angle[k]), 0.0, physicsClientId=self.cid
            )
        self._state = None  # the wheel links' orientations changed

    def remove(self) -> None:
        pb.removeBody(self.body, physicsClientId=self.cid)


__all__ = [
    "ALL_TIRE_MODELS",
    "DEFAULT_PHYSICS_HZ",
    "DRIVEN",
    "S_CARRIERS",
    "WHEEL_LINKS",
    "BodyIndex",
    "Truck",
    "TruckStep",
    "rotation_matrix",
]
