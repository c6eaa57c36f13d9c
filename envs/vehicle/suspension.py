"""The suspension as joint forces: cab mounts, axle springs and dampers, bump stops, bogies.

Springs and dampers are not in the URDF. Each element's compression is ``J @ q`` over the
suspension joints (small angles; one constant Jacobian row per element), its force F
(compression positive) acts on the joints as ``Q = -J.T @ F``. Preloads come from the static
equilibrium of the loaded multibody with every joint at zero, so the vehicle rests at design
height. The compiled law is ``_contact.suspension_forces``; :meth:`Suspension.reference` is the
same law in numpy, its test oracle.

The Kraz axle dampers act on light axles: c dt w ~ 1 at 240 Hz (w from the dampers' inverse
mass matrix W = J M^-1 J^T, taken from the multibody's own mass matrix), so an explicit damper
force is wrong by tens of per cent. The dampers are integrated with the trapezoidal rule:
(I + dt/2 C W) F = C zd, second order, and close to the exact decay (factor (1 - x/2)/(1 + x/2)
= 0.29 against exp(-x) = 0.33 at x = c w dt = 1.1), where backward Euler gives 0.48 and made
the cab's a_w depend on the step by 5 %.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from truckgym.envs.vehicle._contact import suspension_forces
from truckgym.envs.vehicle.layout import Layout


class SuspensionTables(NamedTuple):
    """The constant arrays of the suspension law (what the compiled step takes)."""

    js: np.ndarray  # (n_springs, n_q) spring Jacobian [m per joint unit]
    ks: np.ndarray  # [N/m]
    pre: np.ndarray  # [N] preloads
    travel: np.ndarray  # [m] free travel before the bump stop
    jd: np.ndarray  # (n_dampers, n_q) damper Jacobian
    cd: np.ndarray  # [N s/m]
    deg_c: np.ndarray  # [s/m] degressivity in compression
    deg_e: np.ndarray  # [s/m] in expansion
    w_damp: np.ndarray  # [1/kg] dampers' inverse mass matrix J M^-1 J^T
    x_tab: np.ndarray  # [m] bump-stop deflection table
    f_tab: np.ndarray  # [N] bump-stop force table
    pitch_index: int  # the bogie's free pitch joint in q
    pitch_damping: float  # [N m s/rad] trunnion friction
    pitch_travel: float  # [rad] before the end stops
    half_spread: float  # [m] bogie half wheelbase (end-stop lever)


def supports(p, layout: Layout) -> list[tuple]:
    """Per sprung support of ``layout``: (heave joint, roll joint, x [m], (k, y_spring),
    (c, y_damper, deg_c, deg_e)) from the body parameters."""
    front, rear, *trailer = layout.supports
    out = [
        (*front, p.axle_x[0], p.front_spring, p.front_damper),
        (*rear, p.tandem_x, p.rear_spring, p.rear_damper),
    ]
    if trailer:  # the semitrailer's axles, each on its own springs
        for (heave, roll), x in zip(trailer, p.axle_positions[3:], strict=True):
            out.append((heave, roll, x, p.trailer_spring, p.trailer_damper))
    return out


def lever_loads(weight: float, x_cg: float, x_front: float, x_rear: float) -> tuple[float, float]:
    """[N] static loads on two supports at ``x_front``, ``x_rear`` [m] of a ``weight`` [N] at
    ``x_cg`` [m] (the lever rule)."""
    load_f = weight * (x_cg - x_rear) / (x_front - x_rear)
    return load_f, weight - load_f


def assemble(
    p, layout: Layout, support_loads, cab_load: float, m_inv: np.ndarray
) -> SuspensionTables:
    """The tables for body ``p`` on ``layout``: ``support_loads`` [N] per support (order of
    ``layout.supports``), ``cab_load`` [N] on the four cab mounts, ``m_inv`` the multibody's
    inverse mass matrix over the suspension joints (for the dampers' implicit step)."""
    n_q = len(layout.suspension_joints)
    col = {name: k for k, name in enumerate(layout.suspension_joints)}
    heave, pitch, roll = (col[n] for n in layout.cab_joints)
    a, b = p.cab_mounts
    rows_s, k_s, pre_s, travel_s = [], [], [], []
    rows_d, c_d, deg_c, deg_e = [], [], [], []
    for sx in (1.0, -1.0):  # cab mounts: the cab is above its joints (compression = -e)
        for sy in (1.0, -1.0):
            row = np.zeros(n_q)
            row[[heave, pitch, roll]] = (-1.0, sx * a, -sy * b)
            rows_s.append(row)
            k_s.append(p.cab_mount_stiffness)
            pre_s.append(cab_load / 4)
            travel_s.append(p.cab_travel)
            rows_d.append(row)
            c_d.append(p.cab_mount_damping)
            deg_c.append(0.0)
            deg_e.append(0.0)
    for (h_name, r_name, _x, (k, y_s), (c, y_d, dc, de)), load in zip(
        supports(p, layout), support_loads, strict=True
    ):
        h, r = col[h_name], col[r_name]
        for sy in (1.0, -1.0):
            row = np.zeros(n_q)
            row[[h, r]] = (1.0, sy * y_s)
            rows_s.append(row)
            k_s.append(k)
            pre_s.append(load / 2)
            travel_s.append(p.suspension_travel)
            row = np.zeros(n_q)
            row[[h, r]] = (1.0, sy * y_d)
            rows_d.append(row)
            c_d.append(c)
            deg_c.append(dc)
            deg_e.append(de)
    jd = np.array(rows_d)
    bump = np.array(p.bump_stop).reshape(2, 10)
    (pitch_joint,) = layout.bogie_pitch
    return SuspensionTables(
        js=np.array(rows_s),
        ks=np.array(k_s),
        pre=np.array(pre_s),
        travel=np.array(travel_s),
        jd=jd,
        cd=np.array(c_d),
        deg_c=np.array(deg_c),
        deg_e=np.array(deg_e),
        w_damp=jd @ m_inv @ jd.T,
        x_tab=np.ascontiguousarray(bump[0]),
        f_tab=np.ascontiguousarray(bump[1]),
        pitch_index=col[pitch_joint],
        pitch_damping=p.bogie_pitch_damping,
        pitch_travel=p.bogie_pitch_travel,
        half_spread=p.tandem_half_spread,
    )


def bump(x_tab: np.ndarray, f_tab: np.ndarray, excess: np.ndarray) -> np.ndarray:
    """Bump-stop force [N] for a deflection ``excess`` [m] beyond the travel (table, then the
    last slope)."""
    slope = (f_tab[-1] - f_tab[-2]) / (x_tab[-1] - x_tab[-2])
    inside = np.interp(excess, x_tab, f_tab)
    return np.where(excess > x_tab[-1], f_tab[-1] + slope * (excess - x_tab[-1]), inside)


class Suspension:
    """The suspension's joint forces for a time step ``dt`` [s] (see the module docstring)."""

    def __init__(self, tables: SuspensionTables, dt: float):
        self.tables = tables
        self.dt = dt
        self._eye = np.eye(len(tables.cd))

    def forces(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Joint forces [N or N m] at joint positions ``q`` and rates ``qd`` (compiled)."""
        return suspension_forces(q, qd, self.tables, self.dt)

    def reference(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """The same law in numpy (the test oracle of the compiled kernel)."""
        t = self.tables
        z = t.js @ q  # [m] compression of each spring
        excess = np.abs(z) - t.travel
        stop = np.where(excess > 0, np.sign(z) * bump(t.x_tab, t.f_tab, excess), 0.0)
        f_spring = t.pre + t.ks * z + stop
        zd = t.jd @ qd  # [m/s] compression rate of each damper
        deg = np.where(zd > 0, t.deg_c, t.deg_e)
        c = t.cd / (1.0 + deg * np.abs(zd))  # [N s/m] degressive (Kraz / ADAMS model)
        f_damp = np.linalg.solve(self._eye + 0.5 * self.dt * c[:, None] * t.w_damp, c * zd)
        gen = -(t.js.T @ f_spring) - t.jd.T @ f_damp
        k = t.pitch_index
        theta, omega = q[k], qd[k]
        d = t.half_spread
        over = abs(theta) - t.pitch_travel
        end = d * float(bump(t.x_tab, t.f_tab, np.array(over * d))) if over > 0 else 0.0
        gen[k] += -t.pitch_damping * omega - np.sign(theta) * end
        return gen


__all__ = ["Suspension", "SuspensionTables", "assemble", "bump", "lever_loads", "supports"]
