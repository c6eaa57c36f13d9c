"""Truck parameters (assets/vehicle/truck.toml) and the quantities derived from them.

The payload is what makes the truck "fully loaded": its mass and longitudinal position are not
free inputs but follow from the design axle loads (7 t / 9 t / 9 t) once the curb components
(frame, cab, axles, wheels) are fixed. Static equilibrium on the two suspension supports (the
front axle and the balanced tandem, whose free pitch splits the rear load equally) gives

    sprung mass        M_s  = sum(axle loads) - unsprung masses
    front sprung load  M_sf = front axle load - front unsprung mass
    sprung CG          x_s  = x_tandem * (M_s - M_sf) / M_s
    payload            m_p  = M_s - m_frame - m_cab,   x_p from the sprung CG.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from truckgym.envs.params import check_fields_finite, check_positive, from_asset, unit

G = 9.81  # [m/s^2] standard gravity, as used in the design axle loads


def _vec(n: int):
    def conv(obj, name):
        v = getattr(obj, name)
        arr = tuple(float(x) for x in np.atleast_1d(v))
        if len(arr) != n:
            raise ValueError(f"TruckParams.{name} must have {n} values, got {len(arr)}")
        object.__setattr__(obj, name, arr)

    return conv


_SHAPES = {
    "axle_loads": 3,
    "axle_x": 3,
    "steer_servo": 2,
    "frame_inertia": 3,
    "frame_cg": 2,
    "cab_inertia": 3,
    "cab_cg": 2,
    "cab_mounts": 2,
    "seat": 3,
    "front_axle_inertia": 3,
    "rear_axle_inertia": 3,
    "wheel_inertia": 2,
    "front_spring": 2,
    "front_damper": 4,
    "rear_spring": 2,
    "rear_damper": 4,
    "bump_stop": 20,
    "tire_vertical": 2,
    "contact_length": 2,
    "payload_box": 3,
}


@dataclass(frozen=True)
class TruckParams:
    """Masses [kg], geometry [m], suspension rates of the 6x4 truck (see truck.toml)."""

    axle_loads: tuple = field(metadata=unit("kg"))
    axle_x: tuple = field(metadata=unit("m"))
    track: float = field(metadata=unit("m"))
    frame_mass: float = field(metadata=unit("kg"))
    frame_inertia: tuple = field(metadata=unit("kg m^2"))
    frame_cg: tuple = field(metadata=unit("m"))
    cab_mass: float = field(metadata=unit("kg"))
    cab_inertia: tuple = field(metadata=unit("kg m^2"))
    cab_cg: tuple = field(metadata=unit("m"))
    cab_mounts: tuple = field(metadata=unit("m"))
    cab_mount_stiffness: float = field(metadata=unit("N/m"))
    cab_mount_damping: float = field(metadata=unit("N s/m"))
    cab_travel: float = field(metadata=unit("m"))
    seat: tuple = field(metadata=unit("m"))
    front_axle_mass: float = field(metadata=unit("kg"))
    front_axle_inertia: tuple = field(metadata=unit("kg m^2"))
    knuckle_mass: float = field(metadata=unit("kg"))
    rear_axle_mass: float = field(metadata=unit("kg"))
    rear_axle_inertia: tuple = field(metadata=unit("kg m^2"))
    wheel_mass: float = field(metadata=unit("kg"))
    wheel_inertia: tuple = field(metadata=unit("kg m^2"))
    front_spring: tuple = field(metadata=unit("N/m, m"))
    front_damper: tuple = field(metadata=unit("N s/m, m, s/m, s/m"))
    rear_spring: tuple = field(metadata=unit("N/m, m"))
    rear_damper: tuple = field(metadata=unit("N s/m, m, s/m, s/m"))
    suspension_travel: float = field(metadata=unit("m"))
    bump_stop: tuple = field(metadata=unit("m, N"))
    bogie_pitch_damping: float = field(metadata=unit("N m s/rad"))
    bogie_pitch_travel: float = field(metadata=unit("rad"))
    tire_vertical: tuple = field(metadata=unit("N/m, N s/m"))
    contact_length: tuple = field(metadata=unit("-"))
    max_steer: float = field(metadata=unit("rad"))
    steer_rate: float = field(metadata=unit("rad/s"))
    steer_servo: tuple = field(metadata=unit("Hz, -"))
    payload_box: tuple = field(metadata=unit("m"))
    payload_height: float = field(metadata=unit("m"))

    def __post_init__(self) -> None:
        for name, n in _SHAPES.items():
            _vec(n)(self, name)
        check_fields_finite(self)
        for name in _SHAPES:
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"TruckParams.{name} must be finite")
        check_positive(
            self, *(
                "track frame_mass cab_mass cab_mount_stiffness front_axle_mass knuckle_mass "
                "rear_axle_mass wheel_mass suspension_travel max_steer steer_rate payload_height "
                "cab_travel bogie_pitch_travel"
            ).split(),
        )  # fmt: skip
        if not self.axle_x[0] > self.axle_x[1] > self.axle_x[2]:
            raise ValueError(f"TruckParams.axle_x must decrease front to rear, got {self.axle_x}")
        if min(self.axle_loads) <= 0:
            raise ValueError(f"TruckParams.axle_loads must be > 0, got {self.axle_loads}")
        if abs(self.axle_loads[1] - self.axle_loads[2]) > 1e-9:
            raise ValueError(
                "TruckParams.axle_loads: a balanced tandem carries equal loads on its two axles, "
                f"got {self.axle_loads[1:]}"
            )
        if self.payload_mass <= 0:
            raise ValueError(
                "TruckParams: the design axle loads leave no payload (curb mass "
                f"{self.gross_mass - self.payload_mass:.0f} kg >= gross {self.gross_mass:.0f} kg)"
            )
        if not 0 < self.max_steer < 1.2:
            raise ValueError(f"TruckParams.max_steer must be in (0, 1.2) rad, got {self.max_steer}")
        f_servo, zeta = self.steer_servo
        if not (0.5 <= f_servo <= 200.0 and 0.1 <= zeta <= 5.0):
            raise ValueError(
                "TruckParams.steer_servo must be (frequency in [0.5, 200] Hz, damping ratio in "
                f"[0.1, 5]), got {self.steer_servo}"
            )

    @classmethod
    def from_asset(cls, name: str = "vehicle/truck.toml", **overrides) -> TruckParams:
        return from_asset(cls, name, **overrides)

    # --- derived quantities ------------------------------------------------------------------
    @property
    def gross_mass(self) -> float:
        return float(sum(self.axle_loads))  # [kg]

    @property
    def front_unsprung(self) -> float:
        return self.front_axle_mass + 2 * (self.knuckle_mass + self.wheel_mass)  # [kg]

    @property
    def rear_unsprung(self) -> float:
        return 2 * (self.rear_axle_mass + 2 * self.wheel_mass)  # [kg] both tandem axles

    @property
    def sprung_mass(self) -> float:
        return self.gross_mass - self.front_unsprung - self.rear_unsprung  # [kg]

    @property
    def sprung_front(self) -> float:
        return self.axle_loads[0] - self.front_unsprung  # [kg] carried by the front springs

    @property
    def sprung_rear(self) -> float:
        return self.sprung_mass - self.sprung_front  # [kg] carried by the tandem springs

    @property
    def tandem_x(self) -> float:
        return 0.5 * (self.axle_x[1] + self.axle_x[2])  # [m] bogie trunnion

    @property
    def tandem_half_spread(self) -> float:
        return 0.5 * (self.axle_x[1] - self.axle_x[2])  # [m]

    @property
    def sprung_cg_x(self) -> float:
        """[m] longitudinal CG of frame + cab + payload that gives the design axle loads."""
        x_front = self.axle_x[0]
        return x_front + (self.tandem_x - x_front) * self.sprung_rear / self.sprung_mass

    @property
    def payload_mass(self) -> float:
        return self.sprung_mass - self.frame_mass - self.cab_mass  # [kg]

    @property
    def payload_cg(self) -> tuple[float, float]:
        """[m] (x, z) of the payload block."""
        m_p = self.payload_mass
        x = (
            self.sprung_mass * self.sprung_cg_x
            - self.frame_mass * self.frame_cg[0]
            - self.cab_mass * self.cab_cg[0]
        ) / m_p
        z = self.payload_box[2] + 0.5 * self.payload_height
        return x, z

    def static_wheel_load(self, axle: int) -> float:
        """[N] static normal load of one wheel of ``axle`` (0 front, 1 middle, 2 rear)."""
        return 0.5 * self.axle_loads[axle] * G

    def static_deflection(self, axle: int) -> float:
        return self.static_wheel_load(axle) / self.tire_vertical[0]  # [m]

    def cg_height(self) -> float:
        """[m] height of the whole truck's centre of mass at static equilibrium."""
        _, zp = self.payload_cg
        parts = [
            (self.frame_mass, self.frame_cg[1]),
            (self.cab_mass, self.cab_cg[1]),
            (self.payload_mass, zp),
            (self.front_unsprung + self.rear_unsprung, None),
        ]
        r0 = self.wheel_radius_unloaded
        z_unsprung = r0 - 0.5 * (self.static_deflection(0) + self.static_deflection(1))
        total = sum(m * (z if z is not None else z_unsprung) for m, z in parts)
        return total / self.gross_mass

    @property
    def wheel_radius_unloaded(self) -> float:
        from truckgym.assets import load_toml

        return float(load_toml("tires/truck_315_80R22.5_pac2002.toml")["model"]["UNLOADED_RADIUS"])

    def static_stability_factor(self) -> float:
        """T / (2 h): the rigid-vehicle rollover threshold in g."""
        return self.track / (2.0 * self.cg_height())
