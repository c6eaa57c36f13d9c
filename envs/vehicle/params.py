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

#: [m/s^2] standard gravity (CGPM 1901, ISO 80000-3): the one value of g in the package, for
#: the multibody world, the road loads, the driver and the evaluator's models
G = 9.80665
#: payload fraction range [-]: empty to 50 % overloaded (seen on Chinese long downgrades)
PAYLOAD_RANGE = (0.0, 1.5)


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


@dataclass(frozen=True, kw_only=True)
class ChassisParams:
    """The fields a rigid truck and a tractor share: frame, cab, axles, wheels, suspension and
    steering (units per field). :class:`TruckParams` and
    :class:`~truckgym.envs.vehicle.articulated.ArticulatedParams` add their axle-group loads
    and payload."""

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


@dataclass(frozen=True, kw_only=True)
class TruckParams(ChassisParams):
    """Masses [kg], geometry [m], suspension rates of the 6x4 truck (see truck.toml)."""

    axle_loads: tuple = field(metadata=unit("kg"))
    payload_box: tuple = field(metadata=unit("m"))
    payload_height: float = field(metadata=unit("m"))
    #: fraction of the rated payload (not in truck.toml: a vehicle config sets it)
    payload_fraction: float = field(default=1.0, metadata=unit("-", "0 empty, 1 rated"))

    def __post_init__(self) -> None:
        for name, n in _SHAPES.items():
            _vec(n)(self, name)
        check_fields_finite(self)
        for name in _SHAPES:
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"TruckParams.{name} must be finite")
        check_positive(
            self,
            *(
                "track frame_mass cab_mass cab_mount_stiffness front_axle_mass knuckle_mass "
                "rear_axle_mass wheel_mass suspension_travel max_steer steer_rate payload_height "
                "cab_travel bogie_pitch_travel"
            ).split(),
        )
        if not self.axle_x[0] > self.axle_x[1] > self.axle_x[2]:
            raise ValueError(f"TruckParams.axle_x must decrease front to rear, got {self.axle_x}")
        if min(self.axle_loads) <= 0:
            raise ValueError(f"TruckParams.axle_loads must be > 0, got {self.axle_loads}")
        if abs(self.axle_loads[1] - self.axle_loads[2]) > 1e-9:
            raise ValueError(
                "TruckParams.axle_loads: a balanced tandem carries equal loads on its two axles, "
                f"got {self.axle_loads[1:]}"
            )
        lo, hi = PAYLOAD_RANGE
        if isinstance(self.payload_fraction, bool) or not lo <= self.payload_fraction <= hi:
            raise ValueError(
                f"TruckParams.payload_fraction must be in [{lo:g}, {hi:g}], got "
                f"{self.payload_fraction!r}"
            )
        if self.rated_payload_mass <= 0:
            raise ValueError(
                "TruckParams: the design axle loads leave no payload (curb mass "
                f"{self.curb_mass:.0f} kg >= gross {sum(self.axle_loads):.0f} kg)"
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
    # ``axle_loads`` are the design loads at the rated payload; they fix the rated payload's mass
    # and position. Another payload fraction scales that mass in place (lever rule below).
    @property
    def front_unsprung(self) -> float:
        return self.front_axle_mass + 2 * (self.knuckle_mass + self.wheel_mass)  # [kg]

    @property
    def rear_unsprung(self) -> float:
        return 2 * (self.rear_axle_mass + 2 * self.wheel_mass)  # [kg] both tandem axles

    @property
    def curb_mass(self) -> float:
        return self.frame_mass + self.cab_mass + self.front_unsprung + self.rear_unsprung  # [kg]

    @property
    def tandem_x(self) -> float:
        return 0.5 * (self.axle_x[1] + self.axle_x[2])  # [m] bogie trunnion

    @property
    def tandem_half_spread(self) -> float:
        return 0.5 * (self.axle_x[1] - self.axle_x[2])  # [m]

    @property
    def rated_sprung_mass(self) -> float:
        """[kg] frame + cab + rated payload: the design axle loads less the unsprung masses."""
        return float(sum(self.axle_loads)) - self.front_unsprung - self.rear_unsprung

    @property
    def rated_sprung_cg_x(self) -> float:
        """[m] longitudinal CG of frame + cab + rated payload that gives the design axle loads
        (static equilibrium on the front springs and the balanced tandem)."""
        x_front = self.axle_x[0]
        sprung_rear = self.rated_sprung_mass - (self.axle_loads[0] - self.front_unsprung)
        return x_front + (self.tandem_x - x_front) * sprung_rear / self.rated_sprung_mass

    @property
    def rated_payload_mass(self) -> float:
        return self.rated_sprung_mass - self.frame_mass - self.cab_mass  # [kg]

    @property
    def payload_mass(self) -> float:
        return self.payload_fraction * self.rated_payload_mass  # [kg]

    @property
    def payload_cg(self) -> tuple[float, float]:
        """[m] (x, z) of the payload block (the rated payload's place at every fraction)."""
        m_p = self.rated_payload_mass
        x = (
            self.rated_sprung_mass * self.rated_sprung_cg_x
            - self.frame_mass * self.frame_cg[0]
            - self.cab_mass * self.cab_cg[0]
        ) / m_p
        z = self.payload_box[2] + 0.5 * self.payload_height
        return x, z

    @property
    def static_axle_loads(self) -> tuple[float, float, float]:
        """[kg] static axle loads at this payload: the design loads plus the payload change
        split by the lever rule between the front axle and the tandem (equal on its axles)."""
        dm = (self.payload_fraction - 1.0) * self.rated_payload_mass  # [kg] 0 at rated
        x_f, x_t = self.axle_x[0], self.tandem_x
        front = dm * (self.payload_cg[0] - x_t) / (x_f - x_t)
        rear = 0.5 * (dm - front)
        a = self.axle_loads
        return (a[0] + front, a[1] + rear, a[2] + rear)

    @property
    def gross_mass(self) -> float:
        return float(sum(self.static_axle_loads))  # [kg]

    @property
    def sprung_mass(self) -> float:
        return self.gross_mass - self.front_unsprung - self.rear_unsprung  # [kg]

    def static_wheel_load(self, axle: int) -> float:
        """[N] static normal load of one wheel of ``axle`` (0 front, 1 middle, 2 rear)."""
        return 0.5 * self.static_axle_loads[axle] * G

    def static_deflection(self, axle: int) -> float:
        return self.static_wheel_load(axle) / self.tire_vertical[0]  # [m]

    #: tires per wheel position, per axle (single tires)
    tires_per_wheel = (1, 1, 1)

    @property
    def static_wheel_loads(self) -> np.ndarray:
        """[N] per wheel, front left/right, middle, rear (the balanced tandem: equal)."""
        return np.array([self.static_wheel_load(0)] * 2 + [self.static_wheel_load(1)] * 4)

    @property
    def axle_positions(self) -> tuple[float, ...]:
        return self.axle_x  # [m]

    @property
    def axle_tracks(self) -> tuple[float, ...]:
        return (self.track,) * 3  # [m]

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
