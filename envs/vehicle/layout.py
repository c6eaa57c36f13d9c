"""The multibody templates a vehicle config's ``layout`` names: link and joint names, which
wheel rides on which carrier, which joints carry springs. Pure data (no PyBullet), so that the
body (``truck.py``), the suspension (``suspension.py``) and the URDF (``urdf.py``) agree by
construction and can be read without a client.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Layout:
    """One multibody template.

    Wheel arrays everywhere follow ``wheels`` (front to rear, left before right); wheel ``i`` is
    the link ``wheel_<wheels[i]>``, spins on joint ``spin_<wheels[i]>`` and is carried (its
    forces applied) by the link ``carriers[i]``."""

    name: str
    wheels: tuple[str, ...]
    carriers: tuple[str, ...]  # per wheel: the link its tire forces act on
    suspension_joints: tuple[str, ...]  # joints with suspension forces, in ``q`` order
    steer_joints: tuple[str, ...]  # (left, right) knuckles of the steer axle
    #: (heave, roll) joints of each sprung support: an axle, or a tandem bogie
    supports: tuple[tuple[str, str], ...]
    #: the free pitch joints of balanced bogies (trunnion friction and end stops)
    bogie_pitch: tuple[str, ...]
    cab_joints: tuple[str, str, str]  # heave, pitch, roll of the cab on its mounts
    #: the free joints of a coupling (fifth wheel: yaw, then pitch); none for a rigid vehicle
    articulation: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if len(self.carriers) != len(self.wheels):
            raise ValueError(f"Layout {self.name}: one carrier per wheel")
        for heave, roll in self.supports:
            for j in (heave, roll):
                if j not in self.suspension_joints:
                    raise ValueError(f"Layout {self.name}: support joint {j} is not suspended")

    @property
    def n_wheels(self) -> int:
        return len(self.wheels)

    @property
    def wheel_links(self) -> tuple[str, ...]:
        return tuple(f"wheel_{w}" for w in self.wheels)

    @property
    def spin_joints(self) -> tuple[str, ...]:
        return tuple(f"spin_{w}" for w in self.wheels)

    @property
    def carrier_links(self) -> tuple[str, ...]:
        """The distinct carriers in the order their wheels first appear (the kernel's order)."""
        return tuple(dict.fromkeys(self.carriers))

    @property
    def joints(self) -> tuple[str, ...]:
        """The joints the truck applies forces to: the suspension joints, then steering."""
        return (*self.suspension_joints, *self.steer_joints)

    def index(self, joint: str) -> int:
        """Position of ``joint`` in ``q`` (suspension joints, then steering joints)."""
        return self.joints.index(joint)


RIGID_6X4 = Layout(
    name="rigid_6x4",
    wheels=("fl", "fr", "ml", "mr", "rl", "rr"),
    carriers=("knuckle_fl", "knuckle_fr", "bogie", "bogie", "bogie", "bogie"),
    suspension_joints=(
        "cab_heave",
        "cab_pitch",
        "cab_roll",
        "front_heave",
        "front_roll",
        "rear_heave",
        "rear_roll",
        "rear_pitch",
    ),
    steer_joints=("steer_fl", "steer_fr"),
    supports=(("front_heave", "front_roll"), ("rear_heave", "rear_roll")),
    bogie_pitch=("rear_pitch",),
    cab_joints=("cab_heave", "cab_pitch", "cab_roll"),
)

_TRAILER = tuple(f"t{k}{s}" for k in (1, 2, 3) for s in ("l", "r"))
TRACTOR_SEMITRAILER = Layout(
    name="tractor_semitrailer",
    wheels=(*RIGID_6X4.wheels, *_TRAILER),
    carriers=(*RIGID_6X4.carriers, *(f"trailer_axle_{k}" for k in (1, 2, 3) for _ in "lr")),
    suspension_joints=(
        *RIGID_6X4.suspension_joints,
        *(f"trailer_{j}_{k}" for k in (1, 2, 3) for j in ("heave", "roll")),
    ),
    steer_joints=RIGID_6X4.steer_joints,
    supports=(
        *RIGID_6X4.supports,
        *((f"trailer_heave_{k}", f"trailer_roll_{k}") for k in (1, 2, 3)),
    ),
    bogie_pitch=RIGID_6X4.bogie_pitch,
    cab_joints=RIGID_6X4.cab_joints,
    articulation=("fifth_yaw", "fifth_pitch"),
)

#: the templates by name (``VehicleConfig.layout``)
LAYOUTS: dict[str, Layout] = {t.name: t for t in (RIGID_6X4, TRACTOR_SEMITRAILER)}


def layout(name: str) -> Layout:
    """The template ``name``; ValueError naming the known ones."""
    try:
        return LAYOUTS[name]
    except KeyError:
        raise ValueError(f"layout must be one of {sorted(LAYOUTS)}, got {name!r}") from None


__all__ = ["LAYOUTS", "RIGID_6X4", "TRACTOR_SEMITRAILER", "Layout", "layout"]
