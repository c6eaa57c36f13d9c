"""Air-over-drum service brakes, spring parking brake, brake fade and drum thermal model; the
GSRS brake-temperature model and a safe-descent-speed function built on our model.

Wheel order everywhere: [front-left, front-right, middle-left, middle-right, rear-left,
rear-right]; the parking brake acts on the four drive wheels (middle and rear axles).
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

import numpy as np

try:
    from numba import njit
except ImportError:  # pragma: no cover - numba is a dependency

    def njit(*args, **kwargs):
        return args[0] if args and callable(args[0]) else (lambda f: f)

from truckgym.envs.params import (
    check_fields_finite,
    check_nonnegative,
    check_positive,
    from_asset,
    unit,
)
from truckgym.envs.validation import finite_array, scalar_in_range
from truckgym.envs.vehicle.resistance import (
    MAX_GRADE,
    RoadLoadParams,
    steady_descent_brake_power,
)

__all__ = [
    "DRIVEN",
    "N_WHEELS",
    "BrakeParams",
    "BrakeSystem",
    "GsrsParams",
    "convection_coefficient",
    "descent_temperatures",
    "fade_factor",
    "gsrs_bottom_temperature",
    "gsrs_safe_descent_speed",
    "safe_descent_speed",
    "thermal_step",
]

N_WHEELS = 6
#: Drive (and parking-brake) wheels: the middle and rear axles.
DRIVEN = np.array([False, False, True, True, True, True])
_FRONT = ~DRIVEN

# Unit conversions and physical constants (not parameters).
_KELVIN = 273.15  # [K] at 0 C
_SIGMA = 5.670374419e-8  # Stefan-Boltzmann constant [W/(m^2 K^4)]
_MPH = 0.44704  # [m/s] per mph
_MILE = 1609.344  # [m] per mile
_HP = 745.69987  # [W] per mechanical horsepower
_HOUR = 3600.0  # [s]


def _f_to_c(t_f):
    return (t_f - 32.0) / 1.8


def _c_to_f(t_c):
    return t_c * 1.8 + 32.0


@dataclass(frozen=True)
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
            self, "max_pressure", "max_torque_front", "max_torque_rear", "drum_mass",
            "specific_heat", "cooling_area", "convection_still", "reference_speed",
        )  # fmt: skip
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


@dataclass(frozen=True)
class GsrsParams:
    """GSRS brake-temperature model constants in the publication's US units."""

    k1_intercept: float = field(metadata=unit("1/h", "K1 = a + b V"))
    k1_slope: float = field(metadata=unit("1/(h mph)", "K1 slope"))
    k2_intercept: float = field(metadata=unit("hp/degF", "1/K2 = c + d V"))
    k2_slope: float = field(metadata=unit("hp/(degF mph)", "1/K2 slope"))
    ambient_temperature: float = field(metadata=unit("degF", "T0"))
    initial_temperature: float = field(metadata=unit("degF", "Ti at the top"))
    engine_brake_power: float = field(metadata=unit("hp", "retarding power"))
    temperature_limit: float = field(metadata=unit("degF", "brake limit"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_positive(self, "k1_intercept", "k2_intercept")
        check_nonnegative(self, "k1_slope", "k2_slope", "engine_brake_power")

    @classmethod
    def from_asset(cls, name: str = "vehicle/brakes.toml", **overrides) -> GsrsParams:
        return from_asset(cls, name, table="gsrs", **overrides)


@lru_cache(maxsize=1)
def _default_brakes() -> BrakeParams:
    return BrakeParams.from_asset()


@lru_cache(maxsize=1)
def _default_gsrs() -> GsrsParams:
    return GsrsParams.from_asset()


# ------------------------------------------------------------------------ model functions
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


@njit(cache=True)
def _thermal_kernel(temp, power, speed, dt, c, h_still, h_ref, v_ref, n_exp, area, emissivity,
                    t_amb, t_new, convected, radiated):  # fmt: skip
    """:func:`thermal_step` for one set of drums at one speed, in a loop (no array temporaries);
    fills ``t_new`` [C], ``convected`` [J], ``radiated`` [J] (tested against it)."""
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
    """Six air-over-drum brakes with pneumatic lag, fade, heating and cooling."""

    def __init__(self, params: BrakeParams | None = None):
        self.params = _default_brakes() if params is None else params
        p = self.params
        self._max_torque = p.max_torque  # [N m]
        self._park = np.where(DRIVEN, p.park_torque, 0.0)  # [N m]
        self._fade_t = np.asarray(p.fade_temperatures)
        self._fade_f = np.asarray(p.fade_factors)
        self.reset()

    def reset(self, temperature=None) -> None:
        """Release the brakes and set the drum temperatures [C] (default: ambient)."""
        p = self.params
        t = p.ambient_temperature if temperature is None else temperature
        arr = finite_array("temperature", t)
        if arr.shape not in ((), (N_WHEELS,)):
            raise ValueError(f"temperature must be a scalar or shape (6,), got {arr.shape}")
        if np.any(arr < -60.0) or np.any(arr > 1200.0):
            raise ValueError(f"temperature must be in [-60, 1200] C, got {t!r}")
        self._temp = np.broadcast_to(arr, (N_WHEELS,)).astype(np.float64)
        self._temp0 = self._temp.copy()
        self._fade = np.interp(self._temp, self._fade_t, self._fade_f)
        self._pressure = 0.0  # [kPa]
        self._cmd = 0.0  # pedal command that has reached the chambers [-]
        self._time = 0.0  # [s]
        self._queue: deque[tuple[float, float]] = deque()
        self._failed = bool(np.any(self._temp > p.failure_temperature))
        self._heat_in = np.zeros(N_WHEELS)  # [J]
        self._convected = np.zeros(N_WHEELS)  # [J]
        self._radiated = np.zeros(N_WHEELS)  # [J]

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
        if p.time_constant > 0.0:
            self._pressure += (target - self._pressure) * (1.0 - math.exp(-dt / p.time_constant))
        else:
            self._pressure = target
        service = (self._pressure / p.max_pressure) * self._max_torque
        if park:
            service = np.maximum(service, self._park)
        return service * self._fade

    def absorb(self, dt: float, friction_power, vehicle_speed: float) -> None:
        """Heat the drums with ``friction_power`` (6,) [W] >= 0 for ``dt`` [s] and cool them
        at ``vehicle_speed`` [m/s]; updates fade and the failure flag."""
        if not 0.0 < dt <= 1.0:
            scalar_in_range("dt", dt, 0.0, 1.0, lo_open=True)
        if not -60.0 <= vehicle_speed <= 60.0:
            scalar_in_range("vehicle_speed", vehicle_speed, -60.0, 60.0)
        pw = finite_array("friction_power", friction_power, nonnegative=True)
        if pw.shape != (N_WHEELS,):
            raise ValueError(f"friction_power must have shape (6,), got {pw.shape}")
        self._absorb(float(dt), np.ascontiguousarray(pw, dtype=np.float64), float(vehicle_speed))

    def _absorb(self, dt: float, pw: np.ndarray, vehicle_speed: float) -> None:
        """:meth:`absorb` on checked inputs (the vehicle's hot path): the compiled
        :func:`thermal_step` for six drums."""
        p = self.params
        t_new, conv, rad = np.empty(N_WHEELS), np.empty(N_WHEELS), np.empty(N_WHEELS)
        _thermal_kernel(
            self._temp, pw, vehicle_speed, dt, p.heat_capacity, p.convection_still,
            p.convection_ref, p.reference_speed, p.convection_exponent, p.cooling_area,
            p.emissivity, p.ambient_temperature, t_new, conv, rad,
        )  # fmt: skip
        self._temp = t_new
        self._heat_in += pw * dt
        self._convected += conv
        self._radiated += rad
        self._fade = np.interp(t_new, self._fade_t, self._fade_f)
        if not self._failed and np.any(t_new > self.params.failure_temperature):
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


# ------------------------------------------------------------------------------ descents
def _descent_inputs(downgrade, length, mass):
    d = scalar_in_range("downgrade", downgrade, 0.0, MAX_GRADE)
    length_m = scalar_in_range("length", length, 0.0, 1e5, lo_open=True)
    m = scalar_in_range("mass", mass, 0.0, 1e5, lo_open=True)
    return d, length_m, m


def gsrs_bottom_temperature(
    downgrade: float,
    length: float,
    speed,
    mass: float,
    gsrs: GsrsParams | None = None,
    road: RoadLoadParams | None = None,
    rolling_resistance: float | None = None,
):
    """GSRS brake temperature at the bottom of a constant-speed descent [C].

    T(x) = Ti + (T0 + K2 HP_B - Ti) (1 - exp(-K1 x / V)) in GSRS units (F, hp, mph, miles,
    hours) with K1 = a + b V, K2 = 1 / (c + d V) and HP_B the brake horsepower at constant
    speed after the GSRS engine brake (73 hp). This is the exponential approach from Ti at
    the top to T_inf = T0 + K2 HP_B; reference-data.md writes the bracket as
    (Ti - T0 + K2 HP_B) with T0 outside, which does not start at Ti at x = 0 and is taken to
    be a transcription slip. HP_B uses *our* road loads (aero drag, f_r = 0.015) rather than
    GSRS's drag polynomial, so that a comparison isolates the thermal models.
    ``speed`` [m/s] may be an array.
    """
    d, length_m, m = _descent_inputs(downgrade, length, mass)
    g = _default_gsrs() if gsrs is None else gsrs
    v = finite_array("speed", speed)
    if np.any(v <= 0.0):
        raise ValueError(f"speed must be > 0 m/s, got {speed!r}")
    p_b = np.asarray(
        steady_descent_brake_power(
            v, d, m, g.engine_brake_power * _HP / v, rolling_resistance, road
        )
    )  # [W]
    v_mph = v / _MPH
    k1 = g.k1_intercept + g.k1_slope * v_mph  # [1/h]
    k2 = 1.0 / (g.k2_intercept + g.k2_slope * v_mph)  # [F/hp]
    hours = (length_m / _MILE) / v_mph  # [h]
    t_f = g.initial_temperature + (
        g.ambient_temperature + k2 * p_b / _HP - g.initial_temperature
    ) * (1.0 - np.exp(-k1 * hours))
    t_c = _f_to_c(t_f)
    return float(t_c) if t_c.ndim == 0 else t_c


def descent_temperatures(
    downgrade: float,
    length: float,
    speed,
    mass: float,
    *,
    retarding_force=None,
    retarder: float = 0.0,
    initial_temperature: float = 20.0,
    ambient_temperature: float | None = None,
    brakes: BrakeParams | None = None,
    driveline=None,
    road: RoadLoadParams | None = None,
    rolling_resistance: float | None = None,
    steps: int = 400,
) -> np.ndarray:
    """Drum temperatures [C] at the bottom of a constant-speed descent, with our model.

    The brakes absorb :func:`~truckgym.envs.vehicle.resistance.steady_descent_brake_power`,
    shared among the wheels in proportion to their full-pedal torque (the pedal's split at
    equal wheel spin). ``retarding_force`` [N] is the engine-brake + retarder force at the
    tires; by default the driveline's long-downgrade gear choice
    (:meth:`Driveline.max_retarding_force` with retarder fill ``retarder``). The descent
    time L / v is integrated in ``steps`` exact-convection steps, vectorised over ``speed``
    [m/s] (scalar -> (6,), array (n,) -> (n, 6)).
    """
    d, length_m, m = _descent_inputs(downgrade, length, mass)
    p = _default_brakes() if brakes is None else brakes
    t_amb = p.ambient_temperature if ambient_temperature is None else ambient_temperature
    t_amb = scalar_in_range("ambient_temperature", t_amb, -50.0, 60.0)
    t0 = scalar_in_range("initial_temperature", initial_temperature, -50.0, 1000.0)
    if isinstance(steps, bool) or int(steps) != steps or steps < 1:
        raise ValueError(f"steps must be a positive integer, got {steps!r}")
    v = finite_array("speed", speed)
    scalar = v.ndim == 0
    v = np.atleast_1d(v)
    if v.ndim != 1 or np.any(v <= 0.0) or np.any(v > 60.0):
        raise ValueError(f"speed must be in (0, 60] m/s (scalar or 1-D), got {speed!r}")
    if retarding_force is None:
        if driveline is None:
            driveline = _default_driveline()
        f_ret = np.array([driveline.max_retarding_force(float(x), retarder)[0] for x in v])
    else:
        f_ret = np.broadcast_to(
            finite_array("retarding_force", retarding_force, nonnegative=True), v.shape
        )
    p_total = np.asarray(steady_descent_brake_power(v, d, m, f_ret, rolling_resistance, road))
    share = p.max_torque / p.max_torque.sum()  # (6,)
    power = p_total[:, None] * share[None, :]  # [W] (n, 6)
    dt = (length_m / v / steps)[:, None]  # [s] (n, 1)
    temp = np.full_like(power, t0)
    speed_col = v[:, None]
    for _ in range(int(steps)):
        temp = thermal_step(temp, power, speed_col, dt, p, t_amb)[0]
    return temp[0] if scalar else temp


@lru_cache(maxsize=1)
def _default_driveline():
    from truckgym.envs.vehicle.driveline import Driveline

    return Driveline()


def _scan_safe_speed(temp_fn, limit, v_lo, v_hi, resolution, conservative):
    """Safe speed from a grid scan refined by bisection to 1 mm/s [m/s].

    conservative: the largest speed below the first unsafe grid speed (every scanned speed up
    to it is safe); otherwise the largest safe grid speed (GSRS's wording).
    """
    n = max(2, math.ceil((v_hi - v_lo) / resolution) + 1)
    grid = np.linspace(v_lo, v_hi, n)
    ok = temp_fn(grid) <= limit
    if conservative:
        bad = np.nonzero(~ok)[0]
        k = n - 1 if bad.size == 0 else int(bad[0]) - 1
    else:
        good = np.nonzero(ok)[0]
        k = -1 if good.size == 0 else int(good[-1])
    if k < 0:
        return 0.0
    if k == n - 1:
        return float(v_hi)
    lo, hi = grid[k], grid[k + 1]
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        if temp_fn(np.array([mid]))[0] > limit:
            hi = mid
        else:
            lo = mid
    return float(lo)


def _speed_range(speed_range):
    lo, hi = speed_range
    lo = scalar_in_range("speed_range[0]", lo, 0.0, 60.0, lo_open=True)
    hi = scalar_in_range("speed_range[1]", hi, lo, 60.0, lo_open=True)
    return lo, hi


def safe_descent_speed(
    downgrade: float,
    length: float,
    mass: float,
    *,
    temperature_limit: float | None = None,
    retarder: float = 0.0,
    initial_temperature: float | None = None,
    ambient_temperature: float | None = None,
    speed_range: tuple[float, float] = (5.0 / 3.6, 100.0 / 3.6),
    resolution: float = 0.5 / 3.6,
    conservative: bool = True,
    brakes: BrakeParams | None = None,
    driveline=None,
    road: RoadLoadParams | None = None,
    rolling_resistance: float | None = None,
) -> float:
    """Maximum constant descent speed [m/s] keeping the hottest drum at or below the limit.

    GSRS's definition applied to our model (:func:`descent_temperatures` with the
    driveline's hold-gear engine braking and retarder fill ``retarder``). Defaults follow
    GSRS: limit 260 C (metrics/safety.toml), drums at Ti = 150 F (65.6 C) at the top, ambient
    T0 = 90 F (32.2 C). The speeds in ``speed_range`` [m/s] are scanned every ``resolution``
    and refined by bisection to 1 mm/s. The bottom temperature is not monotonic in speed
    (each gear step changes the engine braking; aero drag grows and the descent gets shorter
    at high speed), so two answers exist: ``conservative=True`` (default) returns the largest
    speed below the first unsafe scanned speed, so that *every* scanned speed up to it is
    safe (what a "stay below" controller needs); ``conservative=False`` returns GSRS's
    "largest V whose bottom temperature stays within the limit", which may have unsafe
    speeds below it. Returns ``speed_range[1]`` if it qualifies and 0.0 if nothing does.
    Brake temperature only: rollover, curves and sight distance are other limits.
    """
    d, length_m, m = _descent_inputs(downgrade, length, mass)
    g = _default_gsrs()
    if temperature_limit is None:
        from truckgym.envs.metrics.safety import safety_params

        temperature_limit = safety_params().brake_temperature_limit
    limit = scalar_in_range("temperature_limit", temperature_limit, 0.0, 1000.0, lo_open=True)
    t0 = _f_to_c(g.initial_temperature) if initial_temperature is None else initial_temperature
    t_amb = _f_to_c(g.ambient_temperature) if ambient_temperature is None else ambient_temperature
    lo, hi = _speed_range(speed_range)
    res = scalar_in_range("resolution", resolution, 0.0, 10.0, lo_open=True)

    def temps(v):
        t = descent_temperatures(
            d,
            length_m,
            v,
            m,
            retarder=retarder,
            initial_temperature=t0,
            ambient_temperature=t_amb,
            brakes=brakes,
            driveline=driveline,
            road=road,
            rolling_resistance=rolling_resistance,
        )
        return t.max(axis=1)

    return _scan_safe_speed(temps, limit, lo, hi, res, conservative)


def gsrs_safe_descent_speed(
    downgrade: float,
    length: float,
    mass: float,
    *,
    gsrs: GsrsParams | None = None,
    speed_range: tuple[float, float] = (5.0 / 3.6, 100.0 / 3.6),
    resolution: float = 0.5 / 3.6,
    conservative: bool = True,
    road: RoadLoadParams | None = None,
    rolling_resistance: float | None = None,
) -> float:
    """The GSRS maximum safe descent speed [m/s] (its model, limit and engine brake; our road
    loads); ``conservative`` as in :func:`safe_descent_speed`."""
    d, length_m, m = _descent_inputs(downgrade, length, mass)
    g = _default_gsrs() if gsrs is None else gsrs
    lo, hi = _speed_range(speed_range)
    res = scalar_in_range("resolution", resolution, 0.0, 10.0, lo_open=True)
    limit = _f_to_c(g.temperature_limit)

    def temps(v):
        return np.atleast_1d(
            gsrs_bottom_temperature(d, length_m, v, m, g, road, rolling_resistance)
        )

    return _scan_safe_speed(temps, limit, lo, hi, res, conservative)
