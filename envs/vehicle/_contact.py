"""Compiled wheel-road contact geometry (numba), the per-step hot path of the truck.

For each wheel: the point of the wheel circle nearest the road plane, its penetration, the wheel
frame in the road plane, the normal load from the radial stiffness and damping, the patch length
(MF 5.2 contact-length formula) and the effective rolling radius. ``truck.py`` documents the
model; this is its loop form (tested against a plain numpy evaluation).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def quat_rotation(q, o, r):
    """Rotation matrix of the quaternion q[o:o+4] (x, y, z, w) into r (3, 3)."""
    x, y, z, w = q[o], q[o + 1], q[o + 2], q[o + 3]
    r[0, 0], r[0, 1], r[0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    r[1, 0], r[1, 1], r[1, 2] = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    r[2, 0], r[2, 1], r[2, 2] = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)


@njit(cache=True)
def wheel_contact(centre, quat, vel, zg, normal, r0, k_tire, c_tire, fz_nom, qa1, qa2, out):
    """Fill ``out`` (17, n), one row per quantity so that each is a contiguous (n,) array:
    contact point (rows 0-2), x_w (3-5), y_w (6-8), fz, patch, radius, vx, vy, deflection
    (9-14), two spare rows. ``k_tire`` [N/m], ``c_tire`` [N s/m] and ``fz_nom`` [N] are per
    wheel (n,): a dual pair is one contact of two tires' stiffness, damping and nominal load,
    so that its patch is each tire's at half the pair's load."""
    n = centre.shape[0]
    for i in range(n):
        qx, qy, qz, qw = quat[i, 0], quat[i, 1], quat[i, 2], quat[i, 3]
        ax = 2.0 * (qx * qy - qz * qw)  # the wheel link's y axis: the spin axis
        ay = 1.0 - 2.0 * (qx * qx + qz * qz)
        az = 2.0 * (qy * qz + qx * qw)
        nx, ny, nz = normal[i, 0], normal[i, 1], normal[i, 2]
        na = nx * ax + ny * ay + nz * az
        dx, dy, dz = nx - na * ax, ny - na * ay, nz - na * az  # n in the wheel plane
        dn = math.sqrt(dx * dx + dy * dy + dz * dz)
        dx, dy, dz = dx / dn, dy / dn, dz / dn
        height_n = (centre[i, 2] - zg[i]) * nz  # distance to the road plane along n
        h = height_n / (dx * nx + dy * ny + dz * nz)  # along the wheel plane
        defl = r0 - h
        out[0, i] = centre[i, 0] - h * dx
        out[1, i] = centre[i, 1] - h * dy
        out[2, i] = centre[i, 2] - h * dz
        xx = ay * nz - az * ny  # x_w = axis x n, forward in the road plane
        xy = az * nx - ax * nz
        xz = ax * ny - ay * nx
        xn = math.sqrt(xx * xx + xy * xy + xz * xz)
        xx, xy, xz = xx / xn, xy / xn, xz / xn
        yx = ny * xz - nz * xy  # y_w = n x x_w
        yy = nz * xx - nx * xz
        yz = nx * xy - ny * xx
        out[3, i], out[4, i], out[5, i] = xx, xy, xz
        out[6, i], out[7, i], out[8, i] = yx, yy, yz
        vx, vy, vz = vel[i, 0], vel[i, 1], vel[i, 2]
        vn = vx * nx + vy * ny + vz * nz
        fz = k_tire[i] * defl - c_tire[i] * vn if defl > 0.0 else 0.0
        fz = max(fz, 0.0)  # a tire pulls nothing
        ratio = fz / fz_nom[i]
        out[9, i] = fz
        out[10, i] = 2.0 * r0 * (qa2 * ratio + qa1 * math.sqrt(ratio)) if fz > 0.0 else 0.0
        out[11, i] = r0 - max(defl, 0.0) / 3.0  # effective rolling radius
        out[12, i] = vx * xx + vy * xy + vz * xz
        out[13, i] = vx * yx + vy * yy + vz * yz
        out[14, i] = defl


@njit(cache=True)
def tire_wrench(geom, fx, fy, mz, force, torque):
    """World force F_x x_w + F_y y_w + F_z n and torque M_z n per wheel."""
    for i in range(geom.shape[1]):
        fz = geom[9, i]
        for k in range(3):
            force[i, k] = fx[i] * geom[3 + k, i] + fy[i] * geom[6 + k, i]
        # the normal is recovered as x_w x y_w (unit, in the road plane's normal direction)
        nx = geom[4, i] * geom[8, i] - geom[5, i] * geom[7, i]
        ny = geom[5, i] * geom[6, i] - geom[3, i] * geom[8, i]
        nz = geom[3, i] * geom[7, i] - geom[4, i] * geom[6, i]
        force[i, 0] += fz * nx
        force[i, 1] += fz * ny
        force[i, 2] += fz * nz
        torque[i, 0] = mz[i] * nx
        torque[i, 1] = mz[i] * ny
        torque[i, 2] = mz[i] * nz


def wheel_contact_reference(centre, quat, vel, zg, normal, r0, k_tire, c_tire, fz_nom, qa1, qa2):
    """The same computation in numpy (the test oracle)."""
    qx, qy, qz, qw = np.asarray(quat).T
    axis = np.stack(
        [2 * (qx * qy - qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz + qx * qw)], axis=1
    )
    down = normal - np.sum(normal * axis, axis=1, keepdims=True) * axis
    down /= np.linalg.norm(down, axis=1, keepdims=True)
    h = (centre[:, 2] - zg) * normal[:, 2] / np.sum(down * normal, axis=1)
    defl = r0 - h
    x_w = np.cross(axis, normal)
    x_w /= np.linalg.norm(x_w, axis=1, keepdims=True)
    y_w = np.cross(normal, x_w)
    vn = np.sum(vel * normal, axis=1)
    fz = np.maximum(np.where(defl > 0, k_tire * defl - c_tire * vn, 0.0), 0.0)
    ratio = fz / fz_nom
    patch = np.where(fz > 0, 2 * r0 * (qa2 * ratio + qa1 * np.sqrt(ratio)), 0.0)
    return {
        "contact": centre - h[:, None] * down,
        "x_w": x_w,
        "y_w": y_w,
        "fz": fz,
        "patch": patch,
        "radius": r0 - np.maximum(defl, 0.0) / 3,
        "vx": np.sum(vel * x_w, axis=1),
        "vy": np.sum(vel * y_w, axis=1),
    }


@njit(cache=True)
def _bump_force(x_tab, f_tab, excess):
    """Bump-stop force [N] beyond the travel: the table, then its last slope."""
    n = x_tab.shape[0]
    if excess >= x_tab[n - 1]:
        slope = (f_tab[n - 1] - f_tab[n - 2]) / (x_tab[n - 1] - x_tab[n - 2])
        return f_tab[n - 1] + slope * (excess - x_tab[n - 1])
    return np.interp(excess, x_tab, f_tab)


@njit(cache=True)
def suspension_forces(q, qd, t, dt):
    """Generalised joint forces of springs (preload, rate, bump stops), degressive dampers
    (trapezoidal in time over ``dt`` [s], see ``suspension.py``) and the bogie's trunnion
    friction and end stops, at joint positions ``q`` and rates ``qd``, for the constant tables
    ``t`` (``suspension.SuspensionTables``)."""
    js, ks, pre, travel, jd, cd = t.js, t.ks, t.pre, t.travel, t.jd, t.cd
    deg_c, deg_e, w_damp, x_tab, f_tab = t.deg_c, t.deg_e, t.w_damp, t.x_tab, t.f_tab
    pitch_index, pitch_damping = t.pitch_index, t.pitch_damping
    pitch_travel, half_spread = t.pitch_travel, t.half_spread
    n_s = js.shape[0]
    n_q = q.shape[0]
    gen = np.zeros(n_q)
    for i in range(n_s):
        z = 0.0
        for j in range(n_q):
            z += js[i, j] * q[j]
        excess = abs(z) - travel[i]
        f = pre[i] + ks[i] * z
        if excess > 0.0:
            f += math.copysign(_bump_force(x_tab, f_tab, excess), z)
        for j in range(n_q):
            gen[j] -= js[i, j] * f
    n_d = jd.shape[0]
    zd = np.empty(n_d)
    c = np.empty(n_d)
    for i in range(n_d):
        v = 0.0
        for j in range(n_q):
            v += jd[i, j] * qd[j]
        zd[i] = v
        deg = deg_c[i] if v > 0.0 else deg_e[i]
        c[i] = cd[i] / (1.0 + deg * abs(v))
    a = np.empty((n_d, n_d))
    rhs = np.empty(n_d)
    for i in range(n_d):
        rhs[i] = c[i] * zd[i]
        for k in range(n_d):
            a[i, k] = 0.5 * dt * c[i] * w_damp[i, k] + (1.0 if i == k else 0.0)
    f_damp = np.linalg.solve(a, rhs)
    for i in range(n_d):
        for j in range(n_q):
            gen[j] -= jd[i, j] * f_damp[i]
    theta = q[pitch_index]
    over = abs(theta) - pitch_travel
    stop = half_spread * _bump_force(x_tab, f_tab, over * half_spread) if over > 0.0 else 0.0
    gen[pitch_index] += -pitch_damping * qd[pitch_index] - math.copysign(stop, theta)
    return gen


@njit(cache=True)
def envelope_points(centre, quat, offsets, xs, ys):
    """Road sample points along each wheel's horizontal heading (axis x z), ``offsets`` [m]
    apart along it; fills ``xs``, ``ys`` (n * len(offsets))."""
    k = offsets.shape[0]
    for i in range(centre.shape[0]):
        qx, qy, qz, qw = quat[i, 0], quat[i, 1], quat[i, 2], quat[i, 3]
        ax = 2.0 * (qx * qy - qz * qw)
        ay = 1.0 - 2.0 * (qx * qx + qz * qz)
        norm = math.hypot(ax, ay)
        hx, hy = ay / norm, -ax / norm
        for j in range(k):
            xs[i * k + j] = centre[i, 0] + hx * offsets[j]
            ys[i * k + j] = centre[i, 1] + hy * offsets[j]


@njit(cache=True)
def envelope_average(z, normal, theta, k, zg, ng, tg):
    """Mean height, renormalised mean normal and mean adhesion of each wheel's k samples."""
    n = zg.shape[0]
    for i in range(n):
        sz, sx, sy, snz, st = 0.0, 0.0, 0.0, 0.0, 0.0
        for j in range(k):
            m = i * k + j
            sz += z[m]
            sx += normal[m, 0]
            sy += normal[m, 1]
            snz += normal[m, 2]
            st += theta[m]
        norm = math.sqrt(sx * sx + sy * sy + snz * snz)
        zg[i] = sz / k
        ng[i, 0], ng[i, 1], ng[i, 2] = sx / norm, sy / norm, snz / norm
        tg[i] = st / k
