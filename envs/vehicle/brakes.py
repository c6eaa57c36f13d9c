"""Air-over-drum service brakes, spring parking brake, brake fade and drum thermal model (the
descent planning built on them: :mod:`truckgym.envs.vehicle.descent`).

One drum per wheel position (a dual pair shares one), in the vehicle config's wheel order
(``VehicleConfig.wheels``: front to rear, left before right). The default is the 6x4 rigid
truck's: [front-left, front-right, middle-left, middle-right, rear-left, rear-right], the
parking brake on the four drive wheels.
Temperatures are in degrees Celsius [C] (kelvin only inside the radiation term).

Model (docs/vehicle_driveline.md has the numbers and the validation):

* pneumatic lag: the pedal command reaches the chambers after ``dead_time`` and the pressure
  follows it with a first-order lag ``time_constant`` (exact exponential update, so the
  response does not depend on the step size); one pressure for all chambers (the farthest
  actuator's, which is what ECE R13's 0.6 s response-time limit is about);
* brake torque capacity per wheel = (p / p_max) * max_torque(axle) * fade(T); the parking
  (spring) brake gives ``park_torque`` on the drive wheels; with both applied a drive wheel
  gets the larger of the two (anti-compounding valve: spring and service forces do not add);
* fade: the lining friction relative to cold, piecewise linear in the drum temperature
  through ``fade_temperatures`` / ``fade_factors`` (1 below the first point);
* thermal: each drum is one lumped heat capacity m c,
  m c dT/dt = P_in - h(v) A (T - T_amb) - eps sigma A (T_K^4 - T_amb,K^4),
  h(v) = h_still + h_ref (|v| / v_ref)^n. P_in is the friction power the vehicle passes in
  (|friction torque x wheel spin|, so the heat is exactly the work the tires did against the
  brakes). Convection is integrated exactly over a step (exponential), radiation explicitly
  at the step start; the energy books (input, convected, radiated) close to round-off;
* failure: :attr:`BrakeSystem.failed` latches once any drum exceeds ``failure_temperature``
  (the env terminates on it); only :meth:`BrakeSystem.reset` clears it.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from dataclasses import dataclass, field
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from truckgym.envs.params import (
    check_fields_finite,
    check_nonnegative,
    check_positive,
    from_asset,
    unit,
)
from truckgym.envs.validation import finite_array, scalar_in_range

__all__ = [
    "DRIVEN",
    "N_WHEELS",
    "BrakeParams",
    "BrakeSystem",
    "convection_coefficient",
    "fade_factor",
    "thermal_step",
]

#: the default (6x4 rigid) wheel count and drive (and parking-brake) wheels: middle and rear
N_WHEELS = 6
DRIVEN = np.array([False, False, True, True, True, True])
_FRONT = ~DRIVEN

# Unit conversions and physical constants (not parameters).
_KELVIN = 273.15  # [K] at 0 C
_SIGMA = 5.670374419e-8  # Stefan-Boltzmann constant [W/(m^2 K^4)]


def _f_to_c(t_f):
    return (t_f - 32.0) / 1.8


def _c_to_f(t_c):
    return t_c * 1.8 + 32.0


@dataclass(frozen=True, kw_only=True)
class BrakeParams:
    """Service/parking brake, fade and drum thermal parameters (assets/vehicle/brakes.toml)."""

    max_pressure: float = field(metadata=unit("kPa", "chamber pressure at full pedal"))
    dead_time: float = field(metadata=unit("s", "pneumatic transport delay"))
    time_constant: float = field(metadata=unit("s", "first-order pressure build-up"))
    max_torque_front: float = field(metadata=unit("N m", "per wheel, full pedal, cold"))
    max_torque_rear: float = field(metadata=unit("N m", "per wheel, full pedal, cold"))
    park_torque: float = field(metadata=unit("N m", "spring brake per drive wheel, cold"))
    drum_mass: float = field(metadata=unit("kg", "drum mass"))
    specific_heat: float = field(metadata=unit("J/(kg K)", "drum specific heat"))
    cooling_area: float = field(metadata=unit("m^2", "drum surface exposed to air"))
    convection_still: float = field(metadata=unit("W/(m^2 K)", "h at standstill"))
    convection_ref: float = field(metadata=unit("W/(m^2 K)", "forced h at reference_speed"))
    reference_speed: float = field(metadata=unit("m/s", "speed of convection_ref"))
    convection_exponent: float = field(metadata=unit("-", "h ~ v^n"))
    emissivity: float = field(metadata=unit("-", "drum emissivity"))
    ambient_temperature: float = field(metadata=unit("degC", "ambient air"))
    fade_temperatures: tuple[float, ...] = field(metadata=unit("degC", "fade table"))
    fade_factors: tuple[float, ...] = field(metadata=unit("-", "friction / cold friction"))
    failure_temperature: float = field(metadata=unit("degC", "brake failure above"))
    #: per trailer wheel position, full pedal, cold (a vehicle with a trailer; else None)
    max_torque_trailer: float | None = field(default=None, metadata=unit("N m", "trailer"))

    def __post_init__(self) -> None:
        name = type(self).__name__
        for f in ("fade_temperatures", "fade_factors"):
            try:
                vals = tuple(float(x) for x in getattr(self, f))
            except TypeError as exc:
                raise ValueError(f"{name}.{f} must be a sequence of numbers") from exc
            if not vals or not all(math.isfinite(x) for x in vals):
                raise ValueError(f"{name}.{f} must be non-empty and finite, got {vals!r}")
            object.__setattr__(self, f, vals)
        check_fields_finite(self)
        check_positive(
            self,
            "max_pressure",
            "max_torque_front",
            "max_torque_rear",
            "max_torque_trailer",
            "drum_mass",
            "specific_heat",
            "cooling_area",
            "convection_still",
            "reference_speed",
        )
        check_nonnegative(self, "dead_time", "time_constant", "park_torque", "convection_ref")
        if not 0.0 <= self.convection_exponent <= 1.5:
            raise ValueError(f"{name}.convection_exponent must be in [0, 1.5]")
        if not 0.0 <= self.emissivity <= 1.0:
            raise ValueError(f"{name}.emissivity must be in [0, 1], got {self.emissivity!r}")
        if not -50.0 <= self.ambient_temperature <= 60.0:
            raise ValueError(f"{name}.ambient_temperature must be in [-50, 60] C")
        ts, fs = self.fade_temperatures, self.fade_factors
        if len(ts) != len(fs):
            raise ValueError(f"{name}.fade_temperatures and fade_factors must have equal length")
        if any(b <= a for a, b in itertools.pairwise(ts)):
            raise ValueError(f"{name}.fade_temperatures must be increasing, got {ts}")
        if fs[0] != 1.0 or any(b > a for a, b in itertools.pairwise(fs)) or fs[-1] <= 0:
            raise ValueError(
                f"{name}.fade_factors must start at 1, not increase and stay > 0, got {fs}"
            )
        if not self.failure_temperature > self.ambient_temperature:
            raise ValueError(f"{name}.failure_temperature must be above ambient_temperature")

    @property
    def heat_capacity(self) -> float:
        """m c of one drum [J/K]."""
        return self.drum_mass * self.specific_heat

    @property
    def max_torque(self) -> np.ndarray:
        """Full-pedal cold torque per wheel [N m], wheel order."""
        t = np.full(N_WHEELS, self.max_torque_rear)
        t[_FRONT] = self.max_torque_front
        return t

    @classmethod
    def from_asset(cls, name: str = "vehicle/brakes.toml", **overrides) -> BrakeParams:
        return from_asset(cls, name, **overrides)


@lru_cache(maxsize=1)
def _default_brakes() -> BrakeParams:
    return BrakeParams.from_asset()


def convection_coefficient(speed, params: BrakeParams | None = None):
    """h(v) = h_still + h_ref (|v| / v_ref)^n [W/(m^2 K)]."""
    p = _default_brakes() if params is None else params
    v = np.abs(finite_array("speed", speed))
    h = p.convection_still + p.convection_ref * (v / p.reference_speed) ** p.convection_exponent
    return float(h) if h.ndim == 0 else h


def fade_factor(temperature, params: BrakeParams | None = None):
    """Lining friction relative to cold at drum ``temperature`` [C] (1 below the fade onset)."""
    p = _default_brakes() if params is None else params
    t = finite_array("temperature", temperature)
    f = np.interp(t, p.fade_temperatures, p.fade_factors)
    return float(f) if f.ndim == 0 else f


def thermal_step(temperature, power, speed, dt, params: BrakeParams, ambient=None):
    """Advance lumped drum temperatures by ``dt`` [s]; no input checks (hot path).

    ``temperature`` [C] and ``power`` [W] broadcast together (e.g. (6,) or (n, 6)); ``speed``
    [m/s] broadcasts against them. Returns (T_new [C], convected [J], radiated [J]) over the
    step. Convection is exact for constant power and speed over the step:
    T_new = T_inf + (T - T_inf) exp(-dt / tau), tau = m c / (h A),
    T_inf = T_amb + (P - Q_rad) / (h A), with Q_rad frozen at the step start.
    """
    p = params
    t_amb = p.ambient_temperature if ambient is None else ambient
    c = p.heat_capacity  # [J/K]
    h_a = (
        p.convection_still
        + p.convection_ref * (np.abs(speed) / p.reference_speed) ** p.convection_exponent
    ) * p.cooling_area  # [W/K]
    tk = temperature + _KELVIN
    ta = t_amb + _KELVIN
    q_rad = p.emissivity * _SIGMA * p.cooling_area * (tk * tk * tk * tk - ta**4)  # [W]
    t_inf = t_amb + (power - q_rad) / h_a  # [C]
    k = h_a / c  # [1/s]
    decay = np.exp(-k * dt)
    t_new = t_inf + (temperature - t_inf) * decay
    # Exact integral of h A (T - T_amb) over the step.
    convected = h_a * ((t_inf - t_amb) * dt + (temperature - t_inf) * (1.0 - decay) / k)
    return t_new, convected, q_rad * dt


class DrumConstants(NamedTuple):
    """The constants of :func:`thermal_step` for one drum (from :class:`BrakeParams`)."""

    heat_capacity: float  # [J/K] m c
    h_still: float  # [W/(m^2 K)] convection at standstill
    h_ref: float  # [W/(m^2 K)] forced convection at v_ref
    v_ref: float  # [m/s]
    n_exp: float  # [-] h ~ v^n
    area: float  # [m^2] cooling area
    emissivity: float  # [-]
    t_amb: float  # [C] ambient air

    @classmethod
    def of(cls, p: BrakeParams) -> DrumConstants:
        return cls(
            p.heat_capacity,
            p.convection_still,
            p.convection_ref,
            p.reference_speed,
            p.convection_exponent,
            p.cooling_area,
            p.emissivity,
            p.ambient_temperature,
        )


@njit(cache=True)
def _thermal_kernel(temp, power, speed, dt, drum, out):
    """:func:`thermal_step` for one set of drums at one speed, in a loop (no array temporaries),
    with the :class:`DrumConstants` ``drum`` as a float64 array (8,); fills the rows of ``out``
    (3, n) = T_new [C], convected [J], radiated [J] (tested against it). Array arguments only:
    numba types them on its fast path (a tuple argument costs microseconds to type per call)."""
    c, h_still, h_ref, v_ref, n_exp = drum[0], drum[1], drum[2], drum[3], drum[4]
    area, emissivity, t_amb = drum[5], drum[6], drum[7]
    t_new, convected, radiated = out[0], out[1], out[2]
    h_a = (h_still + h_ref * (abs(speed) / v_ref) ** n_exp) * area  # [W/K]
    ta = t_amb + _KELVIN
    ta4 = ta * ta * ta * ta
    k = h_a / c  # [1/s]
    decay = math.exp(-k * dt)
    for i in range(temp.shape[0]):
        tk = temp[i] + _KELVIN
        q_rad = emissivity * _SIGMA * area * (tk * tk * tk * tk - ta4)  # [W]
        t_inf = t_amb + (power[i] - q_rad) / h_a  # [C]
        t_new[i] = t_inf + (temp[i] - t_inf) * decay
        convected[i] = h_a * ((t_inf - t_amb) * dt + (temp[i] - t_inf) * (1.0 - decay) / k)
        radiated[i] = q_rad * dt


class BrakeSystem:
    """Air-over-drum brakes, one per wheel, with pneumatic lag, fade, heating and cooling.

    ``max_torque`` [N m] per wheel (full pedal, cold) and ``park`` (the wheels with spring
    brakes) come from the vehicle config; by default the 6x4 rigid truck's, from ``params``."""

    def __init__(self, params: BrakeParams | None = None, max_torque=None, park=None):
        self.params = _default_brakes() if params is None else params
        p = self.params
        self._max_torque = (
            p.max_torque
            if max_torque is None
            else finite_array("max_torque", max_torque, nonnegative=True).astype(np.float64)
        )
        self.n = n = self._max_torque.shape[0]
        park = DRIVEN if park is None else np.asarray(park, dtype=bool)
        if self._max_torque.shape != (n,) or park.shape != (n,):
            raise ValueError(
                f"max_torque and park must be one value per wheel, got shapes "
                f"{self._max_torque.shape} and {park.shape}"
            )
        self._park = np.where(park, p.park_torque, 0.0)  # [N m]
        self._fade_t = np.asarray(p.fade_temperatures)
        self._fade_f = np.asarray(p.fade_factors)
        self._drum = DrumConstants.of(p)
        self._drum_values = np.array(self._drum, dtype=np.float64)  # (the thermal kernel's)
        # the pressure lag's factor 1 - exp(-dt / tau) for the last dt and tau
        self._lag_dt = self._lag_tau = None
        self._lag_k = 0.0
        self.reset()

    def reset(self, temperature=None) -> None:
        """Release the brakes and set the drum temperatures [C] (default: ambient)."""
        p = self.params
        t = p.ambient_temperature if temperature is None else temperature
        arr = finite_array("temperature", t)
        n = self.n
        if arr.shape not in ((), (n,)):
            raise ValueError(f"temperature must be a scalar or shape ({n},), got {arr.shape}")
        if np.any(arr < -60.0) or np.any(arr > 1200.0):
            raise ValueError(f"temperature must be in [-60, 1200] C, got {t!r}")
        self._temp = np.broadcast_to(arr, (n,)).astype(np.float64)
        self._temp0 = self._temp.copy()
        self._fade = np.interp(self._temp, self._fade_t, self._fade_f)
        self._pressure = 0.0  # [kPa]
        self._cmd = 0.0  # pedal command that has reached the chambers [-]
        self._time = 0.0  # [s]
        self._queue: deque[tuple[float, float]] = deque()
        self._failed = bool(np.any(self._temp > p.failure_temperature))
        self._heat_in = np.zeros(n)  # [J]
        self._convected = np.zeros(n)  # [J]
        self._radiated = np.zeros(n)  # [J]

    # ------------------------------------------------------------------------ stepping
    def torque_capacity(self, dt: float, pedal: float, park: bool) -> np.ndarray:
        """Advance the pneumatic lag by ``dt`` [s]; friction torque capacity per wheel [N m].

        ``pedal`` in [0, 1] is the service-brake demand at the start of the step; ``park``
        applies the spring brake on the drive wheels. Fade at the current drum temperatures
        is included. The wheel integrator applies up to this torque against the wheel spin.
        """
        if not 0.0 < dt <= 1.0:
            scalar_in_range("dt", dt, 0.0, 1.0, lo_open=True)
        if not 0.0 <= pedal <= 1.0:
            scalar_in_range("pedal", pedal, 0.0, 1.0)
        p = self.params
        t_start = self._time
        self._time = t_start + dt
        q = self._queue
        q.append((t_start, float(pedal)))
        release = t_start - p.dead_time + 1e-9  # [s] commands issued by then have arrived
        cmd = self._cmd
        while q and q[0][0] <= release:
            cmd = q.popleft()[1]
        self._cmd = cmd
        target = cmd * p.max_pressure
        tau = p.time_constant
        if tau > 0.0:
            if dt != self._lag_dt or tau != self._lag_tau:  # the lag's factor, kept (same floats)
                self._lag_k = 1.0 - math.exp(-dt / tau)
                self._lag_dt, self._lag_tau = dt, tau
            self._pressure += (target - self._pressure) * self._lag_k
        else:
            self._pressure = target
        service = (self._pressure / p.max_pressure) * self._max_torque
        if park:
            np.maximum(service, self._park, out=service)
        service *= self._fade  # (in place: one array per call)
        return service

    def absorb(
        self, dt: float, friction_power, vehicle_speed: float, *, check: bool = True
    ) -> None:
        """Heat the drums with ``friction_power`` (n,) [W] >= 0 for ``dt`` [s] and cool them
        at ``vehicle_speed`` [m/s]; updates fade and the failure flag. ``check=False`` (the
        vehicle's hot path) skips the input checks: ``dt`` and ``vehicle_speed`` must then be
        floats in range, ``friction_power`` a float64 (n,) array >= 0."""
        if check:
            if not 0.0 < dt <= 1.0:
                scalar_in_range("dt", dt, 0.0, 1.0, lo_open=True)
            if not -60.0 <= vehicle_speed <= 60.0:
                scalar_in_range("vehicle_speed", vehicle_speed, -60.0, 60.0)
            pw = finite_array("friction_power", friction_power, nonnegative=True)
            if pw.shape != (self.n,):
                raise ValueError(f"friction_power must have shape ({self.n},), got {pw.shape}")
            dt = float(dt)
            friction_power = np.ascontiguousarray(pw, dtype=np.float64)
            vehicle_speed = float(vehicle_speed)
        out = np.empty((3, self.n))
        _thermal_kernel(self._temp, friction_power, vehicle_speed, dt, self._drum_values, out)
        t_new, conv, rad = out  # the rows
        self._temp = t_new
        self._heat_in += friction_power * dt
        self._convected += conv
        self._radiated += rad
        self._fade = np.interp(t_new, self._fade_t, self._fade_f)
        # (the array's own any(): np.any's dispatch costs 3 us on six values)
        if not self._failed and (t_new > self.params.failure_temperature).any():
            self._failed = True

    # ---------------------------------------------------------------------- read-outs
    @property
    def temperature(self) -> np.ndarray:
        """Drum temperatures [C] (a copy)."""
        return self._temp.copy()

    @property
    def fade_factor(self) -> np.ndarray:
        """Lining friction relative to cold per wheel [-] (a copy)."""
        return self._fade.copy()

    @property
    def pressure(self) -> float:
        """Brake-chamber pressure [kPa]."""
        return self._pressure

    @property
    def failed(self) -> bool:
        """True once any drum has exceeded ``failure_temperature`` (latched until reset)."""
        return self._failed

    @property
    def heat_input(self) -> np.ndarray:
        """Friction heat put into each drum since reset [J]."""
        return self._heat_in.copy()

    @property
    def heat_convected(self) -> np.ndarray:
        """Heat convected to the air since reset [J]."""
        return self._convected.copy()

    @property
    def heat_radiated(self) -> np.ndarray:
        """Heat radiated since reset [J]."""
        return self._radiated.copy()

    @property
    def stored_heat(self) -> np.ndarray:
        """m c (T - T_reset) per drum [J]."""
        return self.params.heat_capacity * (self._temp - self._temp0)
