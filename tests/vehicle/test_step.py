"""The one-call step (``_step.tire_step``) against the step-by-step path, and what it relies on."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from truckgym.envs.roads import Road, straight_grade
from truckgym.envs.vehicle import _step
from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.truck import DEFAULT_PHYSICS_HZ, Truck, rotation_matrix

HZ = DEFAULT_PHYSICS_HZ
DRIVE = np.array([0.0, 0.0, 1000.0, 1000.0, 1000.0, 1000.0])  # [N m]
BRAKE = np.full(6, 500.0)  # [N m]


@pytest.fixture(scope="module")
def road():
    return Road.build(straight_grade(600.0, 0.04, "C"), np.random.default_rng(0))


def _pair(road_or_plane):
    """Two trucks in two clients on the same ground: the one-call path and the general one."""
    trucks = []
    for fused in (True, False):
        cid = pb.connect(pb.DIRECT)
        pb.setGravity(0, 0, -9.81, physicsClientId=cid)
        truck = Truck(cid, road_or_plane)
        assert truck.fused is not None
        if not fused:
            truck.fused = None
        trucks.append(truck)
    return trucks


def _close(trucks):
    for t in trucks:
        pb.disconnect(physicsClientId=t.cid)


@pytest.mark.parametrize("ground", ["road", "plane"])
def test_one_call_step_equals_the_step_by_step_path(ground, road):
    """Same numerics in another order: after 1 s of driving, braking and steering on a class-C
    road the two paths agree to rounding (1e-9 of the loads; a chaotic divergence would grow
    far beyond that)."""
    g = road if ground == "road" else PlaneGround(0.03)
    fused, general = _pair(g)
    try:
        pos, yaw = road.pose(100.0) if ground == "road" else (np.zeros(3), 0.0)
        for t in (fused, general):
            t.reset(pos + np.array([0.0, 0.0, 0.01]), yaw, 16.7)
        for _ in range(HZ):
            a = fused.step(DRIVE, BRAKE, 0.02)
            b = general.step(DRIVE, BRAKE, 0.02)
        for name in ("fx", "fy", "fz", "mz", "omega", "slip_ratio", "slip_angle", "vx", "vy"):
            np.testing.assert_allclose(
                getattr(a, name), getattr(b, name), rtol=1e-9, atol=1e-9 * 40000.0, err_msg=name
            )
        np.testing.assert_allclose(a.contact, b.contact, atol=1e-9)
        np.testing.assert_allclose(fused.state(), general.state(), atol=1e-9)
    finally:
        _close((fused, general))


def test_a_wheel_off_the_road_corridor_falls_back_to_the_general_path(client, road):
    """The compiled road query knows only its hashed corridor; beyond it the step is redone
    through ``road.contact`` (whose fallback finds the nearest centreline sample)."""
    truck = Truck(client, road)
    off = road.spec.cross_section.corridor_half_width + 5.0  # [m] left of the centreline
    pos, yaw = road.pose(100.0, offset=off)
    truck.reset(pos + np.array([0.0, 0.0, 0.5]), yaw, 5.0)
    calls = []
    original = truck._general._apply_tires
    truck._general._apply_tires = lambda *a: calls.append(1) or original(*a)
    for _ in range(5):
        out = truck.step(0.0, 0.0)
    assert len(calls) == 5
    assert np.all(np.isfinite(out.fz))


def test_bad_torques_raise_before_anything_is_integrated(client, road):
    truck = Truck(client, road)
    pos, yaw = road.pose(100.0)
    truck.reset(pos, yaw, 10.0)
    omega = truck.wheels.omega.copy()
    with pytest.raises(ValueError, match="brake_torque"):
        truck.step(0.0, np.array([0.0, -1.0, 0.0, 0.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match="finite"):
        truck.step(np.full(6, np.nan), 0.0)
    with pytest.raises(ValueError, match="steer"):
        truck.step(0.0, 0.0, float("nan"))
    np.testing.assert_array_equal(truck.wheels.omega, omega)


def test_link_states_need_forward_kinematics(client):
    """PyBullet caches link poses before a step's position update: without
    computeForwardKinematics the pose read after stepSimulation is one step old (by v dt).
    The truck reads every link with forward kinematics; this pins the reason."""
    ground = PlaneGround()
    ground.load(client)
    truck = Truck(client, ground)
    truck.reset([0.0, 0.0, 0.0], 0.0, 16.7)
    for _ in range(10):
        truck.step(0.0, 0.0)
    link = truck.index.carrier_links[0]
    pb.stepSimulation(physicsClientId=client)
    stale = pb.getLinkState(truck.body, link, physicsClientId=client)[0]
    fresh = pb.getLinkState(truck.body, link, computeForwardKinematics=1, physicsClientId=client)[0]
    assert fresh[0] - stale[0] == pytest.approx(16.7 / HZ, rel=0.02)  # [m] one step of travel
    assert truck._read_state()[13:16] == pytest.approx(fresh, abs=1e-12)


def test_hubs_from_the_carriers_are_the_wheel_links(client):
    """The one-call step places each hub from its carrier's state (centre offset, velocity
    v + w x r, the carrier's y axis as the spin axis): the same as reading the wheel links."""
    ground = PlaneGround(0.03)
    ground.load(client)
    truck = Truck(client, ground)
    truck.reset([0.0, 0.0, 0.0], 0.0, 15.0)
    for k in range(HZ):
        truck.step(DRIVE, BRAKE, 0.05 * min(1.0, k / HZ))
    carrier = truck.fused.carriers.carrier
    offset = truck.fused.carriers.offset
    wheels = pb.getLinkStates(
        truck.body,
        truck.index.wheel_idx,
        computeLinkVelocity=1,
        computeForwardKinematics=1,
        physicsClientId=client,
    )
    flat = truck.state()
    for i, c in enumerate(carrier):
        s = flat[13 + 13 * c : 26 + 13 * c]
        rot = rotation_matrix(s[3:7])
        arm = rot @ offset[i]
        np.testing.assert_allclose(s[0:3] + arm, wheels[i][0], atol=1e-9)
        np.testing.assert_allclose(s[7:10] + np.cross(s[10:13], arm), wheels[i][6], atol=1e-6)
        np.testing.assert_allclose(rot[:, 1], rotation_matrix(wheels[i][1])[:, 1], atol=1e-9)


def test_steering_servo_holds_the_ackermann_angles_against_the_tires(client):
    ground = PlaneGround()
    ground.load(client)
    truck = Truck(client, ground)
    truck.reset([0.0, 0.0, 0.0], 0.0, 15.0)
    for _ in range(3 * HZ):
        out = truck.step(0.0, 0.0, 0.05)
    knuckles = [
        s[0] for s in pb.getJointStates(truck.body, truck.index.steer_idx, physicsClientId=client)
    ]
    left, right = truck.steering.targets(0.05)
    assert left > right > 0  # left turn: the inner (left) wheel steers more
    np.testing.assert_allclose(knuckles, [left, right], atol=1e-6)  # [rad]
    assert np.max(np.abs(out.mz[:2])) > 50.0  # [N m] against aligning torques


def test_servo_is_stable_for_any_gain():
    """The implicit servo torque decays a disturbed knuckle without overshoot growth even at
    bandwidths far above the step rate (the explicit law would diverge at omega dt > 2)."""
    w, dt = 0.1, 1.0 / HZ  # [1/(kg m^2)], [s]
    for f in (5.0, 50.0, 500.0):  # [Hz]
        angle, rate = 0.01, 0.0
        for _ in range(5 * HZ):
            tau = _step.steer_servo(angle, rate, 0.0, w, 2 * np.pi * f, 1.0, dt)
            rate += dt * w * tau
            angle += dt * rate
        assert abs(angle) < 1e-6, f


def test_vehicle_record_matches_independent_read_outs(client, road):
    """The record kernel (``_step.chassis_record``) against PyBullet's own Euler angles, the
    chassis velocity in its axes and the safety library's load transfer."""
    from truckgym.envs.metrics.safety import axle_load_transfer, vehicle_load_transfer
    from truckgym.envs.vehicle.vehicle import Controls, Vehicle

    veh = Vehicle(client, road)
    pos, yaw = road.pose(100.0)
    veh.reset(pos, yaw, 15.0)
    for k in range(HZ):
        s = veh.step(Controls(throttle=0.3, steer=0.03 * min(1.0, k / HZ)))
    ref, quat, vel, ang, rot = veh.truck.base_state()
    roll, pitch, yaw_ = pb.getEulerFromQuaternion(quat.tolist(), physicsClientId=client)
    assert s.roll == pytest.approx(roll, abs=1e-9)
    assert s.pitch == pytest.approx(-pitch, abs=1e-9)  # nose up positive
    assert s.yaw == pytest.approx(yaw_, abs=1e-9)
    np.testing.assert_allclose(s.position, ref, atol=1e-9)
    v_body = rot.T @ vel
    assert s.speed == pytest.approx(v_body[0], abs=1e-9)
    assert s.sideslip == pytest.approx(np.arctan2(v_body[1], abs(v_body[0])), abs=1e-9)
    assert s.yaw_rate == pytest.approx(rot[:, 2] @ ang, abs=1e-9)
    fz = s.tires.fz
    np.testing.assert_allclose(s.ltr_axle, axle_load_transfer(fz), atol=1e-12)
    assert s.ltr == pytest.approx(float(vehicle_load_transfer(fz)), abs=1e-12)
