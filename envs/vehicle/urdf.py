"""Generate the truck's URDF from ``assets/vehicle/truck.toml``.

The truck is built from the URDF this module generates from its parameters (a
:class:`~truckgym.envs.vehicle.params.TruckParams`, which a vehicle config composes): nothing is
read from a shipped URDF that could disagree with the data. ``truckgym urdf --vehicle NAME``
writes it out for any URDF tool. Topology (22 degrees of freedom with the floating base)::

    chassis (frame + payload, floating base)
    |- cab_heave (prismatic z) - cab_pitch (revolute y) - cab_roll (revolute x) -> cab
    |- front_heave (prismatic z) - front_roll (revolute x) -> front_axle (solid steer axle)
    |     |- steer_fl / steer_fr (revolute z) -> knuckle_* - spin_* (continuous y) -> wheel_*
    |- rear_heave (prismatic z) - rear_roll (revolute x) - rear_pitch (revolute y) -> bogie
          |- spin_ml, spin_mr, spin_rl, spin_rr (continuous y) -> wheel_*

Springs, dampers and bump stops are not in the URDF: :mod:`truckgym.envs.vehicle.truck` applies
them as joint forces (with preloads, so the truck sits at design height with every joint at
zero). The rear bogie's free pitch is the balance beam of the tandem.
"""

from __future__ import annotations

import argparse
import atexit
import hashlib
import logging
import os
import shutil
import tempfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from truckgym.envs.vehicle.params import TruckParams

log = logging.getLogger(__name__)

WHEELS = ("fl", "fr", "ml", "mr", "rl", "rr")
TIRE_WIDTH = 0.318  # [m] WIDTH of the 315/80R22.5 .tir file (render and Bullet-contact shape)
DUAL_SPACING = 0.335  # [m] between the tires of a dual pair (KRAZ rear, reference-data.md)
_TINY_MASS = 1.0  # [kg] massless links are singular in Featherstone; 1 kg is negligible here
_TINY_INERTIA = 0.01  # [kg m^2]

COLOURS = {
    "frame": (0.15, 0.15, 0.17, 1.0),
    "cargo": (0.75, 0.55, 0.25, 1.0),
    "cab": (0.80, 0.10, 0.10, 1.0),
    "axle": (0.30, 0.30, 0.30, 1.0),
    "tire": (0.05, 0.05, 0.05, 1.0),
    "glass": (0.35, 0.55, 0.75, 1.0),
}


def _f(x) -> str:
    return " ".join(f"{float(v):.6g}" for v in np.atleast_1d(x))


def _inertial(mass, inertia, xyz=(0, 0, 0)) -> str:
    ixx, iyy, izz = inertia
    return (
        f'    <inertial><origin xyz="{_f(xyz)}" rpy="0 0 0"/><mass value="{mass:.6g}"/>'
        f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>'
        "</inertial>\n"
    )


def _box(size, xyz, colour, collision=False, name="") -> str:
    geom = f'<geometry><box size="{_f(size)}"/></geometry>'
    out = (
        f'    <visual name={quoteattr(name or colour)}><origin xyz="{_f(xyz)}" rpy="0 0 0"/>'
        f'{geom}<material name="{colour}"><color rgba="{_f(COLOURS[colour])}"/></material>'
        "</visual>\n"
    )
    if collision:
        out += f'    <collision><origin xyz="{_f(xyz)}" rpy="0 0 0"/>{geom}</collision>\n'
    return out


def _cylinder_y(radius, length, xyz, colour, collision=False) -> str:
    geom = f'<geometry><cylinder radius="{radius:.6g}" length="{length:.6g}"/></geometry>'
    rpy = f"{np.pi / 2:.9f} 0 0"  # URDF cylinders run along z; wheels and axles along y
    out = (
        f'    <visual><origin xyz="{_f(xyz)}" rpy="{rpy}"/>{geom}'
        f'<material name="{colour}"><color rgba="{_f(COLOURS[colour])}"/></material></visual>\n'
    )
    if collision:
        out += f'    <collision><origin xyz="{_f(xyz)}" rpy="{rpy}"/>{geom}</collision>\n'
    return out


def _link(name, body="") -> str:
    return f'  <link name="{name}">\n{body}  </link>\n'


def _tiny(name) -> str:
    return _link(name, _inertial(_TINY_MASS, (_TINY_INERTIA,) * 3))


def _joint(name, kind, parent, child, xyz=(0, 0, 0), axis=(0, 0, 1), limit=None) -> str:
    lim = ""
    if limit is not None:
        lim = f'<limit lower="{-limit:.6g}" upper="{limit:.6g}" effort="1e9" velocity="1e3"/>'
    elif kind in ("prismatic", "revolute"):
        lim = '<limit lower="-1" upper="1" effort="1e9" velocity="1e3"/>'
    return (
        f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{_f(xyz)}" rpy="0 0 0"/><axis xyz="{_f(axis)}"/>{lim}</joint>\n'
    )


def _box_inertia(m, size):
    a, b, c = size
    return np.array([b * b + c * c, a * a + c * c, a * a + b * b]) * m / 12.0


def with_payload_block(m_f, cg_f, inertia_f, p):
    """Mass [kg], CG (x, z) [m] and inertia [kg m^2] about the CG of a body (``m_f`` at
    ``cg_f`` with ``inertia_f``) carrying the payload block of ``p`` (a uniform box)."""
    m_p = p.payload_mass
    xf, zf = cg_f
    xp, zp = p.payload_cg
    box = (p.payload_box[0], p.payload_box[1], p.payload_height)
    m = m_f + m_p
    x = (m_f * xf + m_p * xp) / m
    z = (m_f * zf + m_p * zp) / m
    inertia = np.array(inertia_f) + _box_inertia(m_p, box)
    for mi, xi, zi in ((m_f, xf, zf), (m_p, xp, zp)):  # parallel-axis shifts to the joint CG
        dx, dz = xi - x, zi - z
        inertia += mi * np.array([dz * dz, dx * dx + dz * dz, dx * dx])
    return m, (x, z), inertia


def chassis_mass_properties(p: TruckParams):
    """Mass [kg], CG (x, z) [m] and inertia [kg m^2] about the CG of frame + payload."""
    return with_payload_block(p.frame_mass, p.frame_cg, p.frame_inertia, p)


def design_wheel_centre_heights(p: TruckParams) -> tuple[float, float]:
    """[m] static wheel-centre heights of the front axle and the tandem."""
    r0 = p.wheel_radius_unloaded
    return r0 - p.static_deflection(0), r0 - p.static_deflection(1)


def build_urdf(p: TruckParams | None = None) -> str:
    """The URDF of a body's parameters: the rigid 6x4 truck (``TruckParams``) or, for an
    ``ArticulatedParams``, the tractor-semitrailer (``urdf_articulated.py``)."""
    p = p or TruckParams.from_asset()
    if not isinstance(p, TruckParams):
        from truckgym.envs.vehicle.urdf_articulated import build_articulated_urdf

        return build_articulated_urdf(p)
    r0 = p.wheel_radius_unloaded
    zf, zr = design_wheel_centre_heights(p)
    m_c, (xc, zc), i_c = chassis_mass_properties(p)
    xp, _ = p.payload_cg
    box_l, box_w, floor = p.payload_box
    body_h = 2.2  # [m] cargo body height (render and rollover contact); the payload fills 1.6 m
    rails_x0, rails_x1 = p.cab_cg[0] + 1.2, p.axle_x[2] - 1.6  # [m] frame rail ends
    out = [
        '<?xml version="1.0"?>\n<!-- generated by truckgym.envs.vehicle.urdf from '
        'a vehicle config; do not edit by hand -->\n<robot name="truck_6x4">\n'
    ]
    chassis = _inertial(m_c, i_c, (xc, 0.0, zc)) + frame_rails(rails_x0, rails_x1)
    chassis += _box(
        (box_l, box_w, body_h), (xp, 0.0, floor + body_h / 2), "cargo", collision=True, name="cargo"
    )
    out.append(_link("chassis", chassis))
    out += cab_links(p)
    out += front_axle_links(p, zf, r0)
    out += tandem_links(p, zr, r0, p.track, 1)
    out.append("</robot>\n")
    return "".join(out)


def frame_rails(rails_x0: float, rails_x1: float) -> str:
    """Visual rails and the collision box of a frame from ``rails_x0`` back to ``rails_x1``."""
    rail_len = rails_x0 - rails_x1
    out = ""
    for side in (1, -1):
        out += _box(
            (rail_len, 0.12, 0.30),
            (rails_x1 + rail_len / 2, side * 0.43, 0.95),
            "frame",
            name=f"rail_{side}",
        )
    out += _box(
        (rail_len, 0.98, 0.30),
        (rails_x1 + rail_len / 2, 0, 0.95),
        "frame",
        collision=True,
        name="frame_collision",
    )
    return out


def cab_links(p) -> list[str]:
    """The cab on four mounts: heave, pitch, roll about the cab centre."""
    out = [_tiny("cab_heave_link"), _tiny("cab_pitch_link")]
    cab = _inertial(p.cab_mass, p.cab_inertia)
    cab += _box((2.3, 2.5, 1.9), (0, 0, 0), "cab", collision=True, name="cab")
    cab += _box((0.05, 2.2, 0.8), (1.16, 0, 0.35), "glass", name="windscreen")
    out.append(_link("cab", cab))
    out.append(
        _joint(
            "cab_heave",
            "prismatic",
            "chassis",
            "cab_heave_link",
            (p.cab_cg[0], 0, p.cab_cg[1]),
            (0, 0, 1),
            4 * p.cab_travel,
        )
    )
    out.append(
        _joint(
            "cab_pitch", "revolute", "cab_heave_link", "cab_pitch_link", axis=(0, 1, 0), limit=0.3
        )
    )
    out.append(_joint("cab_roll", "revolute", "cab_pitch_link", "cab", axis=(1, 0, 0), limit=0.3))
    return out


def _wheel(name: str, p, r0: float, tires: int) -> str:
    """A wheel link: one tire, or a dual pair as one body of twice the mass and inertia."""
    inertia = (p.wheel_inertia[0], p.wheel_inertia[1], p.wheel_inertia[0])
    if tires == 1:
        wheel = _inertial(p.wheel_mass, inertia)
        wheel += _cylinder_y(r0, TIRE_WIDTH, (0, 0, 0), "tire", collision=True)
        wheel += _cylinder_y(0.29, TIRE_WIDTH + 0.01, (0, 0, 0), "axle")  # rim
        return _link(name, wheel)
    wheel = _inertial(2 * p.wheel_mass, tuple(2 * x for x in inertia))
    for dy in (-0.5 * DUAL_SPACING, 0.5 * DUAL_SPACING):
        wheel += _cylinder_y(r0, TIRE_WIDTH, (0, dy, 0), "tire", collision=True)
        wheel += _cylinder_y(0.29, TIRE_WIDTH + 0.01, (0, dy, 0), "axle")
    return _link(name, wheel)


def front_axle_links(p, zf: float, r0: float) -> list[str]:
    """The solid steer axle on leaf springs (heave, roll) with its two steered knuckles."""
    half_t = 0.5 * p.track
    out = [_tiny("front_heave_link")]
    axle = _inertial(p.front_axle_mass, p.front_axle_inertia)
    axle += _cylinder_y(0.06, p.track - TIRE_WIDTH, (0, 0, 0), "axle")
    out.append(_link("front_axle", axle))
    out.append(
        _joint(
            "front_heave",
            "prismatic",
            "chassis",
            "front_heave_link",
            (p.axle_x[0], 0, zf),
            (0, 0, 1),
            4 * p.suspension_travel,
        )
    )
    out.append(
        _joint(
            "front_roll", "revolute", "front_heave_link", "front_axle", axis=(1, 0, 0), limit=0.4
        )
    )
    for side, sign in (("l", 1), ("r", -1)):
        out.append(_link(f"knuckle_f{side}", _inertial(p.knuckle_mass, (0.1, 0.1, 0.1))))
        out.append(
            _joint(
                f"steer_f{side}",
                "revolute",
                "front_axle",
                f"knuckle_f{side}",
                (0, sign * half_t, 0),
                (0, 0, 1),
                p.max_steer + 0.1,
            )
        )
        out.append(_wheel(f"wheel_f{side}", p, r0, 1))
        out.append(
            _joint(
                f"spin_f{side}", "continuous", f"knuckle_f{side}", f"wheel_f{side}", axis=(0, 1, 0)
            )
        )
    return out


def tandem_links(p, zr: float, r0: float, track: float, tires: int) -> list[str]:
    """The balanced tandem: one bogie carrying both drive axles, its pitch free."""
    half_t = 0.5 * track
    out = [_tiny("rear_heave_link"), _tiny("rear_roll_link")]
    d = p.tandem_half_spread
    ia = np.array(p.rear_axle_inertia) * 2 + 2 * p.rear_axle_mass * np.array([0, d * d, d * d])
    bogie = _inertial(2 * p.rear_axle_mass, ia)
    for x in (d, -d):
        bogie += _cylinder_y(0.07, track - TIRE_WIDTH, (x, 0, 0), "axle")
    bogie += _box((2 * d, 0.12, 0.12), (0, 0.43, 0.15), "axle", name="beam_l")
    bogie += _box((2 * d, 0.12, 0.12), (0, -0.43, 0.15), "axle", name="beam_r")
    out.append(_link("bogie", bogie))
    out.append(
        _joint(
            "rear_heave",
            "prismatic",
            "chassis",
            "rear_heave_link",
            (p.tandem_x, 0, zr),
            (0, 0, 1),
            4 * p.suspension_travel,
        )
    )
    out.append(
        _joint(
            "rear_roll", "revolute", "rear_heave_link", "rear_roll_link", axis=(1, 0, 0), limit=0.4
        )
    )
    out.append(
        _joint(
            "rear_pitch",
            "revolute",
            "rear_roll_link",
            "bogie",
            axis=(0, 1, 0),
            limit=2 * p.bogie_pitch_travel,
        )
    )
    for name, x in (("m", d), ("r", -d)):
        for side, sign in (("l", 1), ("r", -1)):
            out.append(_wheel(f"wheel_{name}{side}", p, r0, tires))
            out.append(
                _joint(
                    f"spin_{name}{side}",
                    "continuous",
                    "bogie",
                    f"wheel_{name}{side}",
                    (x, sign * half_t, 0),
                    (0, 1, 0),
                )
            )
    return out


def urdf_file(p: TruckParams) -> str:
    """Path of a file holding ``build_urdf(p)`` (PyBullet loads URDF from files only): one
    per distinct text in this process's temporary folder, written once and reused."""
    text = build_urdf(p)
    key = hashlib.sha256(text.encode()).hexdigest()[:16]
    path = Path(tempfile.gettempdir()) / f"truckgym-{os.getpid()}" / f"truck_{key}.urdf"
    if not path.is_file():
        if not path.parent.is_dir():
            path.parent.mkdir(parents=True, exist_ok=True)
            atexit.register(shutil.rmtree, path.parent, ignore_errors=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(text)
        tmp.replace(path)  # atomic: a reader never sees half a file
    return str(path)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from truckgym.envs.vehicle.config import DEFAULT_VEHICLE

    parser.add_argument(
        "--vehicle",
        default=DEFAULT_VEHICLE,
        help="preset name or vehicle TOML (default %(default)s)",
    )
    parser.add_argument(
        "--payload",
        type=float,
        default=1.0,
        help="fraction of the rated payload, 0-1.5 (default 1)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("out/truck.urdf"),
        help="where to write (default %(default)s)",
    )


def run(
    vehicle: str = "rigid_6x4_retarder", payload: float = 1.0, out: Path | str = "out/truck.urdf"
) -> Path:
    """Write the URDF of ``vehicle`` at ``payload``; returns the path written."""
    from truckgym.envs.vehicle.config import VehicleConfig

    config = VehicleConfig.coerce(vehicle, payload)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(config.urdf())
    log.info("wrote %s (%s, payload %g)", out, config.name, config.payload)
    return out


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
