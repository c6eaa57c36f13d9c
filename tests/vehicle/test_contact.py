"""The compiled wheel-road contact geometry agrees with its numpy statement."""

from __future__ import annotations

import numpy as np

from truckgym.envs.vehicle._contact import wheel_contact, wheel_contact_reference


def test_contact_kernel_matches_numpy_for_tilted_wheels_on_inclined_rough_ground():
    rng = np.random.default_rng(5)
    n = 200
    centre = rng.normal(size=(n, 3))
    centre[:, 2] = 0.5 + rng.uniform(-0.08, 0.08, n)
    # wheel orientations: yaw anywhere, small roll/camber and pitch
    yaw = rng.uniform(-np.pi, np.pi, n)
    roll = rng.uniform(-0.1, 0.1, n)
    pitch = rng.uniform(-1.0, 1.0, n)
    cy, sy, cr, sr, cp, sp = (
        np.cos(yaw / 2),
        np.sin(yaw / 2),
        np.cos(roll / 2),
        np.sin(roll / 2),
        np.cos(pitch / 2),
        np.sin(pitch / 2),
    )
    quat = np.stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ],
        axis=1,
    )
    vel = rng.normal(scale=10.0, size=(n, 3))
    zg = rng.uniform(-0.05, 0.05, n)
    normal = np.column_stack([rng.uniform(-0.12, 0.12, (n, 2)), np.ones(n)])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    # per-wheel stiffness, damping and nominal load: single tires and dual pairs (x2) mixed
    tires = np.where(np.arange(n) % 3 == 0, 2.0, 1.0)
    args = (0.548, 1e6 * tires, 5000.0 * tires, 35000.0 * tires, 0.1692, 0.0485)
    out = np.zeros((17, n))
    wheel_contact(centre, quat, vel, zg, normal, *args, out)
    out = out.T
    ref = wheel_contact_reference(centre, quat, vel, zg, normal, *args)
    np.testing.assert_allclose(out[:, 0:3], ref["contact"], atol=1e-12)
    np.testing.assert_allclose(out[:, 3:6], ref["x_w"], atol=1e-12)
    np.testing.assert_allclose(out[:, 6:9], ref["y_w"], atol=1e-12)
    for col, key in ((9, "fz"), (10, "patch"), (11, "radius"), (12, "vx"), (13, "vy")):
        np.testing.assert_allclose(out[:, col], ref[key], rtol=1e-12, atol=1e-9)
    assert np.any(out[:, 9] == 0.0) and np.any(out[:, 9] > 0.0)  # some wheels in the air
    # the wheel frame is orthonormal and lies in the road plane
    dots = np.einsum("ij,ij->i", out[:, 3:6], normal)
    np.testing.assert_allclose(dots, 0.0, atol=1e-12)


def test_suspension_kernel_matches_its_numpy_statement(client):
    from truckgym.envs.vehicle.ground import PlaneGround
    from truckgym.envs.vehicle.truck import Truck

    truck = Truck(client, PlaneGround())
    rng = np.random.default_rng(2)
    for _ in range(200):
        q = rng.normal(scale=0.05, size=8)  # beyond the travel now and then: bump stops
        q[7] = rng.normal(scale=0.1)  # bogie pitch past its end stops sometimes
        qd = rng.normal(scale=0.5, size=8)
        np.testing.assert_allclose(
            truck.suspension.forces(q, qd), truck.suspension.reference(q, qd), rtol=1e-10, atol=1e-6
        )
