"""A vehicle as data: :class:`VehicleConfig`, composed from part files and validated.

A vehicle TOML (``assets/vehicle/presets/*.toml``, or a user's own file) names its parts, each a
parameter file in the project's format (a unit and a source on every value):

.. code-block:: toml

    [vehicle]
    name = "rigid_6x4_retarder"
    description = "..."
    layout = "rigid_6x4"            # the multibody template the body is assembled on

    [parts]
    body = "vehicle/truck.toml"      # masses, geometry, suspension, payload box
    brakes = "vehicle/brakes.toml"
    driveline = "vehicle/driveline.toml"
    endurance_brake = "vehicle/endurance/hydrodynamic_retarder.toml"   # or "none"
    driver = "vehicle/driver.toml"
    wheel = "tires/truck_315_80R22.5_wheel.toml"
    road_loads = "vehicle/resistance.toml"

    [endurance_brake]
    kind = "retarder"                # retarder | exhaust | none

    [[axles]]                        # front to rear
    name = "front"
    unit = "truck"
    tires = "single"                 # single | dual
    steered = true
    driven = false
    braked = true
    suspension = "solid_axle_leaf"

    [params.rated_gross_mass]        # closes the mass books of the body's design axle loads
    value = 25000.0
    unit = "kg"
    source = "..."

    [driver.retarder_force_max]      # the cruise controller's design capacities
    value = 17000.0
    unit = "N"
    source = "..."

A part reference is a packaged asset path (``vehicle/truck.toml``) or, in a user's file, a path
relative to that file (``./my_body.toml``). ``[overrides.<part>.<field>]`` tables change single
values of a part (value, unit, source, as in the part file). Everything derived (masses, axle
loads, CG, the URDF, the driver's design mass) comes from here and nowhere else.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np

from truckgym.envs.tires import WheelParams
from truckgym.envs.vehicle.articulated import ArticulatedParams
from truckgym.envs.vehicle.brakes import BrakeParams
from truckgym.envs.vehicle.driveline import RPM, DrivelineParams
from truckgym.envs.vehicle.driver_params import DriverParams
from truckgym.envs.vehicle.endurance import EnduranceBrake
from truckgym.envs.vehicle.params import G, TruckParams
from truckgym.envs.vehicle.resistance import RoadLoadParams

PRESET_DIR = "vehicle/presets"
#: the vehicle of the environments when none is given
DEFAULT_VEHICLE = "rigid_6x4_retarder"
#: the seed paper's kind of truck (a Chinese 3-axle rigid, no retarder): its reproduction's default
PAPER_VEHICLE = "rigid_6x4_exhaust"
#: multibody templates and their axle topology (steered, driven per axle)
LAYOUTS: dict[str, tuple[tuple[bool, bool], ...]] = {
    "rigid_6x4": ((True, False), (False, True), (False, True)),
    "tractor_semitrailer": ((True, False), (False, True), (False, True), *((False, False),) * 3),
}
#: the axle names of the three observation groups of each layout
LAYOUT_GROUPS: dict[str, tuple[tuple[str, ...], ...]] = {
    "rigid_6x4": (("front",), ("middle",), ("rear",)),
    "tractor_semitrailer": (
        ("steer",),
        ("drive_1", "drive_2"),
        ("trailer_1", "trailer_2", "trailer_3"),
    ),
}
TIRES = ("single", "dual")
SUSPENSIONS = ("solid_axle_leaf", "tandem_bogie_leaf", "trailer_axle_leaf")
#: the body part's parameter class of each layout
BODIES = {"rigid_6x4": TruckParams, "tractor_semitrailer": ArticulatedParams}
_PARTS = {
    "body": TruckParams,
    "brakes": BrakeParams,
    "driveline": DrivelineParams,
    "driver": DriverParams,
    "wheel": WheelParams,
    "road_loads": RoadLoadParams,
}
_AXLE_KEYS = {"name", "unit", "tires", "steered", "driven", "braked", "suspension"}
_TOP_KEYS = {"vehicle", "parts", "endurance_brake", "axles", "params", "driver", "overrides"}
_MASS_CLOSURE = 1e-3  # [-] relative: rated_gross_mass against the body's design axle loads


@dataclass(frozen=True)
class AxleConfig:
    """One axle: where it is, what it carries and what it does."""

    name: str
    unit: str  # the vehicle unit it belongs to ("truck", "tractor", "trailer")
    x: float  # [m] along the unit, x = 0 at its front axle, forward positive
    track: float  # [m]
    tires: str  # single | dual
    steered: bool
    driven: bool
    braked: bool
    suspension: str

    @property
    def n_tires(self) -> int:
        return 2 if self.tires == "single" else 4


@dataclass(frozen=True, kw_only=True)
class VehicleConfig:
    """A validated vehicle: its parts, its axles and its payload fraction.

    ``payload`` is the fraction of the rated payload in [0, 1.5]: 0 empty, 1 rated, above 1
    overloaded (common on Chinese long downgrades; studied, not refused). The payload keeps the
    rated block's geometry and position (a denser or lighter cargo): its mass scales, so the
    static axle loads change by the lever rule and nothing else does.
    """

    name: str
    description: str
    layout: str
    body: TruckParams | ArticulatedParams
    brakes: BrakeParams
    driveline: DrivelineParams
    endurance: EnduranceBrake | None
    driver: DriverParams
    wheel: WheelParams
    road_loads: RoadLoadParams
    axles: tuple[AxleConfig, ...]
    rated_gross_mass: float  # [kg]
    sources: tuple[tuple[str, str], ...] = ()  # (part, where it was read)

    def __post_init__(self) -> None:
        topo = LAYOUTS.get(self.layout)
        if topo is None:
            raise ValueError(
                f"vehicle.layout must be one of {sorted(LAYOUTS)}, got {self.layout!r}"
            )
        if len(self.axles) != len(topo):
            raise ValueError(
                f"axles: layout {self.layout!r} has {len(topo)} axles, the file gives "
                f"{len(self.axles)}"
            )
        for k, (ax, (steered, driven)) in enumerate(zip(self.axles, topo, strict=True)):
            if (ax.steered, ax.driven) != (steered, driven):
                raise ValueError(
                    f"axles[{k}] ({ax.name}): layout {self.layout!r} has steered={steered}, "
                    f"driven={driven} there, got steered={ax.steered}, driven={ax.driven}"
                )
            want = "single" if self.body.tires_per_wheel[k] == 1 else "dual"
            if ax.tires != want:
                raise ValueError(
                    f"axles[{k}].tires: the body of layout {self.layout!r} carries {want} tires "
                    f"there, got {ax.tires!r}"
                )
            if not ax.braked:
                raise ValueError(f"axles[{k}].braked: every axle of {self.layout!r} is braked")
        want = [n for group in LAYOUT_GROUPS[self.layout] for n in group]
        if [a.name for a in self.axles] != want:
            raise ValueError(
                f"axles: layout {self.layout!r} names its axles {want} (front to rear), got "
                f"{[a.name for a in self.axles]}"
            )
        n_driven = 2 * sum(a.driven for a in self.axles)  # wheel positions (a dual pair is one)
        if self.driveline.driven_wheels != n_driven:
            raise ValueError(
                f"driveline.driven_wheels is {self.driveline.driven_wheels}, the axles drive "
                f"{n_driven} wheel positions"
            )
        if self.brakes.max_torque_trailer is None and any(
            not (a.steered or a.driven) for a in self.axles
        ):
            raise ValueError("brakes.max_torque_trailer is missing: the vehicle has trailer axles")
        if not math.isfinite(self.rated_gross_mass) or self.rated_gross_mass <= 0.0:
            raise ValueError(f"params.rated_gross_mass must be > 0 kg, got {self.rated_gross_mass}")
        b = self.body
        design = float(sum(b.axle_loads if isinstance(b, TruckParams) else b.design_loads))
        if abs(design - self.rated_gross_mass) > _MASS_CLOSURE * self.rated_gross_mass:
            raise ValueError(
                f"params.rated_gross_mass ({self.rated_gross_mass:g} kg) does not close with the "
                f"body's design axle loads ({design:g} kg; tolerance {_MASS_CLOSURE:.1%})"
            )
        if self.driver.mass != self.gross_mass:
            raise ValueError(
                f"driver.mass ({self.driver.mass:g} kg) must be the gross mass "
                f"({self.gross_mass:g} kg): it is derived, not set"
            )
        wheelbase = self.body.axle_x[0] - self.body.tandem_x  # [m]
        if self.driver.wheelbase != wheelbase:
            raise ValueError(
                f"driver.wheelbase ({self.driver.wheelbase:g} m) must be the front axle to "
                f"tandem centre distance ({wheelbase:g} m): it is derived, not set"
            )

    # ------------------------------------------------------------------ construction
    @classmethod
    def presets(cls) -> tuple[str, ...]:
        """The names of the packaged vehicles."""
        folder = files("truckgym.assets") / "vehicle" / "presets"
        return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))

    @classmethod
    def from_preset(cls, name: str, payload: float = 1.0) -> VehicleConfig:
        """A packaged vehicle at ``payload`` (fraction of the rated payload, [0, 1.5])."""
        names = cls.presets()
        if name not in names:
            raise ValueError(f"vehicle must be one of {list(names)}, got {name!r}")
        from truckgym.envs.vehicle.config_toml import payload_fraction, preset

        return preset(name, payload_fraction(payload))

    @classmethod
    def from_toml(cls, path: str | Path, payload: float = 1.0) -> VehicleConfig:
        """A vehicle from a user's TOML file; part paths starting with ``./`` or ``../`` are
        relative to that file."""
        p = Path(path)
        try:
            doc = tomllib.loads(p.read_text())
        except FileNotFoundError as exc:
            raise ValueError(f"vehicle TOML {str(p)!r} does not exist") from exc
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"vehicle TOML {str(p)!r} is not valid TOML: {exc}") from exc
        from truckgym.envs.vehicle.config_toml import build, payload_fraction

        return build(doc, str(p), p.parent, payload_fraction(payload))

    @classmethod
    def coerce(cls, vehicle: str | VehicleConfig, payload: float | None = None) -> VehicleConfig:
        """``vehicle`` (a preset name, a TOML path or a config) at ``payload`` (None: the
        config's own, or 1.0 for a name)."""
        if isinstance(vehicle, VehicleConfig):
            return vehicle if payload is None else vehicle.with_payload(payload)
        if not isinstance(vehicle, str):
            raise ValueError(
                f"vehicle must be a preset name, a TOML path or a VehicleConfig, got {vehicle!r}"
            )
        f = 1.0 if payload is None else payload
        if vehicle.endswith(".toml"):
            return cls.from_toml(vehicle, f)
        return cls.from_preset(vehicle, f)

    def with_payload(self, payload: float) -> VehicleConfig:
        """The same vehicle at another payload fraction."""
        from truckgym.envs.vehicle.config_toml import payload_fraction

        f = payload_fraction(payload)
        if f == self.payload:
            return self
        body = dataclasses.replace(self.body, payload_fraction=f)
        driver = dataclasses.replace(self.driver, mass=body.gross_mass)
        return dataclasses.replace(self, body=body, driver=driver)

    # ------------------------------------------------------------------ derived
    @property
    def payload(self) -> float:
        """[-] fraction of the rated payload."""
        return self.body.payload_fraction

    @property
    def gross_mass(self) -> float:
        """[kg] at this payload."""
        return self.body.gross_mass

    @property
    def axle_loads(self) -> tuple[float, ...]:
        """[kg] static load of each axle, front to rear, at this payload."""
        return self.body.static_axle_loads

    @property
    def rated_payload_mass(self) -> float:
        return self.body.rated_payload_mass  # [kg]

    @property
    def payload_mass(self) -> float:
        return self.body.payload_mass  # [kg]

    @property
    def curb_mass(self) -> float:
        return self.gross_mass - self.payload_mass  # [kg]

    @property
    def engine_power(self) -> float:
        """[W] rated: the largest full-load torque x speed on the engine map."""
        d = self.driveline
        return max(
            t * w * RPM for t, w in zip(d.full_load_torque, d.engine_speed_points, strict=True)
        )

    @property
    def power_to_weight(self) -> float:
        """[kW/t] rated engine power over the gross mass."""
        return self.engine_power / self.gross_mass  # W/kg = kW/t

    @property
    def endurance_brake_kind(self) -> str:
        return "none" if self.endurance is None else self.endurance.kind

    @property
    def endurance_brake_max_power(self) -> float:
        """[W] largest retarding power of the endurance brake alone (not the engine's drag)."""
        e = self.endurance
        if e is None:
            return 0.0
        if e.kind == "retarder":
            return float(e.max_power)
        top = self.driveline.max_engine_speed * RPM
        pts = [min(x * RPM, top) for x in e.engine_speed_points]
        return float(max(e.engine_torque(w) * w for w in pts))

    @property
    def wheels(self) -> tuple[str, ...]:
        """Wheel names, front to rear, left before right (the order of every wheel array)."""
        out = []
        for ax in self.axles:
            out += [f"{ax.name}_l", f"{ax.name}_r"]
        return tuple(out)

    @property
    def axle_groups(self) -> tuple[tuple[int, ...], ...]:
        """The axles (indices) of the three groups the observation reports, front to rear:
        the steer axle, then the next axle or tandem, then the rearmost axle or group (a rigid
        6x4: front, middle, rear; a tractor-semitrailer: steer, drive tandem, trailer)."""
        names = [ax.name for ax in self.axles]
        return tuple(tuple(names.index(n) for n in group) for group in LAYOUT_GROUPS[self.layout])

    @property
    def wheel_groups(self) -> tuple[tuple[int, ...], ...]:
        """The wheels (indices into every wheel array) of each of :attr:`axle_groups`."""
        return tuple(
            tuple(i for a in group for i in (2 * a, 2 * a + 1)) for group in self.axle_groups
        )

    @property
    def brake_torques(self) -> np.ndarray:
        """[N m] full-pedal cold brake torque per wheel position: the steer axle's, the drive
        axles' and the trailer axles' of the brakes part."""
        b = self.brakes
        out = []
        for ax in self.axles:
            t = (
                b.max_torque_front
                if ax.steered
                else b.max_torque_rear
                if ax.driven
                else (b.max_torque_trailer)
            )
            out += [t, t]
        return np.array(out, dtype=np.float64)

    @property
    def parking_wheels(self) -> np.ndarray:
        """The wheel positions with spring (parking) brakes: the driven axles'."""
        return np.array([ax.driven for ax in self.axles for _ in range(2)])

    def static_stability_factor(self) -> float:
        """T / (2 h) [g]: the rigid-vehicle rollover threshold."""
        return self.body.static_stability_factor()

    def urdf(self) -> str:
        """The multibody of this vehicle as URDF text (generated, never read from a file)."""
        from truckgym.envs.vehicle.urdf import build_urdf

        return build_urdf(self.body)

    def info(self) -> dict[str, Any]:
        """What ``info["vehicle"]`` reports."""
        return {
            "name": self.name,
            "payload": self.payload,  # [-]
            "gross_mass": self.gross_mass,  # [kg]
            "axle_loads": list(self.axle_loads),  # [kg]
            "endurance_brake": self.endurance_brake_kind,
            "endurance_brake_max_power": self.endurance_brake_max_power,  # [W]
            "power_to_weight": self.power_to_weight,  # [kW/t]
        }

    def static_wheel_loads(self) -> tuple[float, ...]:
        """[N] per wheel, in the order of :attr:`wheels`."""
        out = []
        for m in self.axle_loads:
            out += [0.5 * m * G] * 2
        return tuple(out)


def default_config() -> VehicleConfig:
    """The environments' default vehicle at rated payload."""
    return VehicleConfig.from_preset(DEFAULT_VEHICLE)


__all__ = [
    "DEFAULT_VEHICLE",
    "LAYOUTS",
    "PAPER_VEHICLE",
    "AxleConfig",
    "VehicleConfig",
    "default_config",
]
