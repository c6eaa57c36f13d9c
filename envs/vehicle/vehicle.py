"""The complete truck: body and tires (``truck.py``), driveline, brakes, road loads.

:class:`Vehicle` is what the environments drive. One :meth:`Vehicle.step` is one physics step:
driver controls in, a :class:`VehicleState` record out (per-wheel forces and slips, body motion,
seat acceleration for ISO 2631, roll, sideslip, load transfer, brake temperatures, gear).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from truckgym.envs.validation import scalar_in_range
from truckgym.envs.vehicle._record import (
    C_AX,
    C_AY,
    C_LTR,
    C_LTR_AXLE,
    C_PITCH,
    C_ROLL,
    C_SEAT_X,
    C_SEAT_Z,
    C_SIDESLIP,
    C_SPEED,
    C_X,
    C_YAW,
    C_YAW_RATE,
    C_Z,
    M_COM,
    M_DT,
    M_HEAT,
    M_PREV,
    M_RR,
    M_SEAT,
    n_chassis,
    vehicle_record,
)
from truckgym.envs.vehicle.abs import AbsController, AbsParams
from truckgym.envs.vehicle.brakes import BrakeSystem
from truckgym.envs.vehicle.config import VehicleConfig, default_config
from truckgym.envs.vehicle.driveline import Driveline
from truckgym.envs.vehicle.resistance import RoadLoadParams
from truckgym.envs.vehicle.truck import Truck, TruckStep, rotation_matrix


@dataclass(frozen=True)
class Controls:
    """Driver inputs for one step (ranges are checked)."""

    throttle: float = 0.0  # [0, 1] accelerator pedal
    brake: float = 0.0  # [0, 1] service brake pedal
    retarder: float = 0.0  # [0, 1] auxiliary retarder level
    steer: float = 0.0  # [rad] road-wheel (bicycle) steering command, positive left
    park: bool = False  # spring brakes on the tandem
    hold_gear: bool = False  # keep a low gear for engine braking on a descent
    neutral: bool = False  # clutch open (coast-down tests)
    downshift: bool = False  # hold_gear plus one gear down where the engine speed allows

    def __post_init__(self) -> None:
        t, b, r, s = self.throttle, self.brake, self.retarder, self.steer
        if (  # floats in range pass at once; anything else gets the full checks and messages
            type(t) is float
            and type(b) is float
            and type(r) is float
            and type(s) is float
            and 0.0 <= t <= 1.0
            and 0.0 <= b <= 1.0
            and 0.0 <= r <= 1.0
            and -1.2 <= s <= 1.2
        ):
            return
        for name in ("throttle", "brake", "retarder"):
            scalar_in_range(f"Controls.{name}", getattr(self, name), 0.0, 1.0)
        scalar_in_range("Controls.steer", self.steer, -1.2, 1.2)


@dataclass(slots=True, kw_only=True)
class VehicleState:
    """The per-step record (SI units; wheel arrays in the order of ``VehicleConfig.wheels``).

    A plain slotted dataclass (not frozen): one is built every physics step."""

    time: float  # [s]
    position: np.ndarray  # [m] chassis reference (front axle centre, ground level)
    yaw: float  # [rad]
    pitch: float  # [rad] nose up positive (about the chassis y axis)
    roll: float  # [rad] right side down positive (about the chassis x axis)
    speed: float  # [m/s] forward speed of the chassis CG
    accel_long: float  # [m/s^2] chassis CG, forward
    accel_lat: float  # [m/s^2] chassis CG, to the left
    yaw_rate: float  # [rad/s]
    sideslip: float  # [rad] atan2(v_left, v_forward) at the CG
    seat_accel: np.ndarray  # [m/s^2] (x, y, z) at the seat point, cab axes (no gravity)
    ltr_axle: np.ndarray  # [-] load transfer ratio per axle, front to rear
    ltr: float  # [-] whole vehicle
    tires: TruckStep
    brake_temperature: np.ndarray  # [C]
    brake_fade: np.ndarray  # [-] friction factor
    brake_failed: bool
    brake_power: np.ndarray  # [W] heat into each drum this step
    gear: int
    engine_speed: float  # [rad/s]
    retarder_power: float  # [W]
    aero_force: float  # [N]


def _new_state(values: tuple) -> VehicleState:
    """A :class:`VehicleState` of its field ``values``, in the fields' order, without the
    dataclass ``__init__`` (its 22 keywords cost 2 us per step to parse; checked below)."""
    s = _new(VehicleState)
    (
        s.time,
        s.position,
        s.yaw,
        s.pitch,
        s.roll,
        s.speed,
        s.accel_long,
        s.accel_lat,
        s.yaw_rate,
        s.sideslip,
        s.seat_accel,
        s.ltr_axle,
        s.ltr,
        s.tires,
        s.brake_temperature,
        s.brake_fade,
        s.brake_failed,
        s.brake_power,
        s.gear,
        s.engine_speed,
        s.retarder_power,
        s.aero_force,
    ) = values
    return s


_new = object.__new__
# _new_state sets every field, in order (its attribute names follow its two globals)
if _new_state.__code__.co_names[2:] != tuple(f.name for f in fields(VehicleState)):
    raise ImportError("_new_state does not set the fields of VehicleState in their order")

THERMAL_PERIOD = 0.1  # [s] brake heat balance update period (drum time constants: minutes)


class Vehicle:
    """Truck body + driveline + brakes + aerodynamic drag in one PyBullet client.

    ``config`` is the vehicle (:class:`~truckgym.envs.vehicle.config.VehicleConfig`; default
    the environments' default preset at rated payload); ``truck``, ``driveline``, ``brakes`` and
    ``road_loads`` replace single parts (tests). ``anti_lock``: ABS on the service brakes
    (:meth:`set_anti_lock`; default off, so that full-pedal stops lock wheels as before).
    ``truck_kwargs`` go to the :class:`~truckgym.envs.vehicle.truck.Truck` built when no
    ``truck`` is given: ``tire_model`` (default ``"lugre"``), ``dt`` [s] (default
    1 / ``DEFAULT_PHYSICS_HZ``) and the others of its keywords; ``params``, ``wheel`` and
    ``layout_name`` default to the config's."""

    def __init__(
        self,
        client_id: int,
        ground,
        *,
        config: VehicleConfig | None = None,
        truck: Truck | None = None,
        driveline: Driveline | None = None,
        brakes: BrakeSystem | None = None,
        road_loads: RoadLoadParams | None = None,
        anti_lock: bool | AbsParams = False,
        **truck_kwargs,
    ):
        self.config = c = default_config() if config is None else config
        if not isinstance(c, VehicleConfig):
            raise ValueError(f"config must be a VehicleConfig, got {type(c).__name__}")
        truck_kwargs.setdefault("params", c.body)
        truck_kwargs.setdefault("wheel", c.wheel)
        truck_kwargs.setdefault("layout_name", c.layout)
        self.truck = truck or Truck(client_id, ground, **truck_kwargs)
        self.dt = self.truck.dt
        self.cid = self.truck.cid
        radius = float(
            np.mean(self.truck.r0 - self.truck.design_wheel_load / self.truck.k_wheel / 3)
        )
        self.driveline = driveline or Driveline(
            c.driveline, wheel_radius=radius, endurance=c.endurance
        )
        self.brakes = brakes or BrakeSystem(c.brakes, c.brake_torques, c.parking_wheels)
        self.road_loads = road_loads or c.road_loads
        n = len(c.wheels)
        # the record kernel's memory (_record.vehicle_record): CG offset, seat, last velocities,
        # dt, f_r r0, and the brake heat; the named views below share it
        self._mem = mem = np.zeros(M_HEAT + n)
        self._com_offset = mem[M_COM : M_COM + 3]
        self._com_offset[:] = self.truck.base_com_offset
        self._seat_local = mem[M_SEAT : M_SEAT + 3]  # [m] set at reset
        mem[M_DT] = self.dt
        mem[M_RR] = self.truck.wheel.rolling_resistance * self.truck.r0  # [m] f_r r0
        rl = self.road_loads
        self._drag_coefficient = 0.5 * rl.air_density * rl.drag_area  # [kg/m], resistance.py
        self._prev = mem[M_PREV : M_PREV + 7]  # the last step (flag, velocities)
        self._speed = None  # [m/s] forward speed of the CG after the last step
        n = len(c.wheels)
        driven = [ax.driven for ax in c.axles for _ in range(2)]
        self._driven = tuple(i for i, d in enumerate(driven) if d)  # the driven wheels
        d0, d1 = self._driven[0], self._driven[-1] + 1
        # a slice when the driven wheels are neighbours (every preset), else their indices
        self._driven_sel = (
            slice(d0, d1) if self._driven == tuple(range(d0, d1)) else np.array(self._driven)
        )
        self._inv_driven = 1.0 / len(self._driven)
        self._zero = np.zeros(n)
        self._zero.flags.writeable = False
        self._zero_list = [0.0] * n
        self._n_wheels = n
        self._extra = np.zeros(n)  # [kg m^2] the driveline's inertia at the driven wheels
        self._n_chassis = n_chassis(n // 2)
        self._heat = mem[M_HEAT:]  # [J] brake heat not yet given to the thermal model
        self._heat_speed = 0.0  # [m] distance over the same interval
        self._heat_time = 0.0  # [s]
        self.set_anti_lock(anti_lock)

    def reset(
        self,
        position,
        yaw: float,
        speed: float = 0.0,
        pitch: float = 0.0,
        *,
        gear: int | None = None,
        brake_temperature=None,
    ) -> None:
        self.truck.reset(position, yaw, speed, pitch)
        self.driveline.reset(vehicle_speed=speed, gear=gear)
        self.brakes.reset(brake_temperature)
        if self.abs is not None:
            self.abs.reset()
        self._read_drums()
        p = self.truck.p
        # seat point in the cab link frame (the cab link sits at its centre, truck.toml)
        self._seat_local[:] = (p.seat[0] - p.cab_cg[0], p.seat[1], p.seat[2] - p.cab_cg[1])
        self._prev[:] = 0.0
        self._speed = None
        self._heat[:] = 0.0
        self._heat_speed = 0.0
        self._heat_time = 0.0

    def set_anti_lock(self, anti_lock: bool | AbsParams) -> None:
        """ABS on the service brakes (:mod:`~truckgym.envs.vehicle.abs`): ``False`` off,
        ``True`` with ``assets/vehicle/abs.toml``, or an :class:`AbsParams`. ``self.abs`` is the
        controller (``None``: off); switching starts it from rest."""
        if isinstance(anti_lock, AbsParams):
            self.abs = AbsController(len(self.config.wheels), anti_lock)
        elif anti_lock is True:
            self.abs = AbsController(len(self.config.wheels))
        elif anti_lock is False:
            self.abs = None
        else:
            raise ValueError(f"anti_lock must be a bool or an AbsParams, got {anti_lock!r}")

    def set_ground(self, ground) -> None:
        """Drive on another ground (see :meth:`Truck.set_ground`); call :meth:`reset` next."""
        self.truck.set_ground(ground)

    def _read_drums(self) -> None:
        """Drum temperatures and fade, shared read-only by the records until they change."""
        self._temperature = self.brakes.temperature
        self._fade = self.brakes.fade_factor
        self._temperature.setflags(write=False)
        self._fade.setflags(write=False)

    def flush_heat(self) -> None:
        """Give the brake heat accumulated since the last thermal update to the drums now."""
        if self._heat_time <= 0.0:
            return
        t = self._heat_time
        speed = min(max(self._heat_speed / t, -60.0), 60.0)
        power = self._heat / t  # [W] >= 0 by construction (|friction torque x spin| x share)
        if not math.isfinite(float(power.sum())):
            raise ValueError(f"brake heat must be finite, got {power}")  # physics left its range
        self.brakes.absorb(t, power, speed, check=False)
        self._read_drums()
        self._heat[:] = 0.0
        self._heat_speed = 0.0
        self._heat_time = 0.0

    # ------------------------------------------------------------------ step
    def step(self, controls: Controls) -> VehicleState:
        truck = self.truck
        if self._speed is None:  # first step after a reset
            flat = truck.state()
            self._speed = float(rotation_matrix(flat[3:7])[:, 0] @ flat[7:10])
        # the chassis state at the end of the last step is this step's start: no second query
        speed = self._speed  # [m/s] forward speed of the chassis CG
        if controls.neutral:
            drive = self._zero
            extra = None
            gear, w_engine, p_ret = self.driveline.gear, 0.0, 0.0
        else:
            wheels = truck.wheels
            # Python floats: the same sum as over the numpy scalars, for less
            omega = wheels.omega.tolist() if wheels is not None else self._zero_list
            w_sum = 0.0
            for i in self._driven:
                w_sum += omega[i]
            w_drive = self._inv_driven * w_sum  # [rad/s] mean spin of the driven wheels
            dl = self.driveline.step(
                self.dt,
                controls.throttle,
                controls.retarder,
                w_drive,
                speed,
                hold_gear=controls.hold_gear,
                downshift=controls.downshift,
            )
            sel = self._driven_sel
            drive = np.zeros(self._n_wheels)  # [N m] on the driven wheels (the record keeps it)
            drive[sel] = dl.wheel_torque
            extra = self._extra  # [kg m^2] (read by the step only: one buffer, zero elsewhere)
            extra[sel] = dl.reflected_inertia
            gear, w_engine, p_ret = dl.gear, dl.engine_speed, dl.retarder_power
        brake_cap = self.brakes.torque_capacity(self.dt, controls.brake, controls.park)
        if self.abs is not None:  # ABS: the modulator valves on the last step's wheel slips
            brake_cap = self.abs.modulate(brake_cap, self.dt, speed)
        drag = self._drag_coefficient * speed * abs(speed)  # [N] (no wind), resistance.py
        step = truck.step(
            drive, brake_cap, controls.steer, extra_inertia=extra, chassis_force=(-drag, 0.0, 0.0)
        )
        if self.abs is not None:
            self.abs.observe(step)
        self._heat_speed += speed * self.dt
        return self._record(step, brake_cap, gear, w_engine, p_ret, drag)

    def _record(self, step, brake_cap, gear, w_engine, p_ret, drag) -> VehicleState:
        truck = self.truck
        flat = truck.state()
        out = np.empty(self._n_chassis)  # this step's record: the state's arrays view into it
        power = np.empty(self._zero.shape[0])
        vehicle_record(flat, truck.s_cab, step.record, brake_cap, self._mem, power, out)
        # The drums' thermal time constants are minutes: their heat balance is advanced every
        # THERMAL_PERIOD with the energy accumulated exactly at every physics step.
        self._heat_time += self.dt
        if self._heat_time >= THERMAL_PERIOD - 1e-12:
            self.flush_heat()
        c = out.tolist()
        self._speed = c[C_SPEED]
        return _new_state(
            (  # the fields of VehicleState, in order
                truck.time,
                out[C_X : C_Z + 1],
                c[C_YAW],
                c[C_PITCH],
                c[C_ROLL],
                c[C_SPEED],
                c[C_AX],
                c[C_AY],
                c[C_YAW_RATE],
                c[C_SIDESLIP],
                out[C_SEAT_X : C_SEAT_Z + 1],
                out[C_LTR_AXLE:],
                c[C_LTR],
                step,
                self._temperature,
                self._fade,
                self.brakes.failed,
                power,
                int(gear),
                float(w_engine),
                float(p_ret),
                float(drag),
            )
        )
