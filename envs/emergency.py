"""The emergency stop: full service brake from the current state to standstill, judged
against JTG D20's truck stopping sight distance.

:func:`emergency_stop` takes a :class:`~truckgym.envs.vehicle.vehicle.Vehicle` or a truck
environment (:class:`~truckgym.envs.truck_env.TruckEnv`, wrapped or not). From the state it is
in (speed, drum temperatures and their fade, the ABS setting) it applies the full service
brake (pedal 1, clutch open, no endurance brake: the service brakes alone, as UN ECE R13's
Type-0 test with the engine disconnected) until the chassis is at standstill, and returns
:class:`StopResult` as a dict: stopping distance, peak deceleration, MFDD, wheel-lock time,
lateral deviation, drum temperature rise, and the criterion.

In an environment the built-in driver keeps steering along the lane at its rate (what ABS
is for: a locked front axle cannot steer), the lane offset is the driver's and the episode's
rollover and lane-departure limits end the stop early (``outcome``). On a bare vehicle the
steering is held and the lateral deviation is measured from the line of the initial heading.
``at_station`` first drives on, at the current speed under the vehicle's cruise controller,
to a station [m] of the env's road (a bare vehicle: a distance [m] from where it is).

**Criterion** (:class:`SightDistance`, ``assets/envs/emergency_stop.toml``): JTG D20's truck
stopping sight distance for the design speed on the grade of the stop,
``S = V t / 3.6 + V^2 / (254 (f + i))`` (``i`` = dz/ds < 0 downhill: JTG's ``f - i``), ``V``
the class's running speed, ``t`` the reaction time, ``f`` the friction; every JTG value there is
*unverified*. The stop's total distance is the reaction distance at the speed the stop started
from, ``v_0 t``, plus the simulated braking distance (from the pedal, so the brakes' pneumatic
response is in it); the stop *overruns* by what that exceeds ``S``.

The module lives with the environments (not in ``eval``): the env's ``emergency_stop_at``
option runs it inside an episode and the reward charges its overrun, and the envs import
nothing from ``eval`` (docs/architecture.md).
"""

from __future__ import annotations

import bisect
import functools
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from truckgym.assets import load_toml
from truckgym.envs.params import check_fields_finite, check_positive, from_asset, unit

__all__ = [
    "OUTCOMES",
    "SightDistance",
    "StopParams",
    "StopResult",
    "emergency_stop",
    "run_stop",
    "sight_distance",
    "stop_params",
]

#: how a stop can end: standstill, or one of the env's failures, or out of time
OUTCOMES = ("stopped", "timeout", "numerical", "rollover", "lane_departure")


@dataclass(frozen=True)
class StopParams:
    """How the manoeuvre is run and measured (``assets/envs/emergency_stop.toml``)."""

    standstill_speed: float = field(metadata=unit("m/s", "the stop is over below this"))
    max_time: float = field(metadata=unit("s", "a stop longer than this is a timeout"))
    mfdd_start: float = field(metadata=unit("-", "MFDD window starts at this x v0"))
    mfdd_end: float = field(metadata=unit("-", "MFDD window ends at this x v0"))
    lock_slip: float = field(metadata=unit("-", "braking slip that counts as locked"))
    lock_report_speed: float = field(metadata=unit("km/h", "lock time counted above this"))
    peak_window: float = field(metadata=unit("s", "peak deceleration window"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_positive(self, *self.__dataclass_fields__)
        if not 0.0 < self.mfdd_end < self.mfdd_start < 1.0:
            raise ValueError("StopParams: need 0 < mfdd_end < mfdd_start < 1")
        if not self.lock_slip <= 1.0:
            raise ValueError("StopParams.lock_slip must be in (0, 1]")

    @classmethod
    def from_asset(cls, relative_path: str = "envs/emergency_stop.toml", **overrides) -> StopParams:
        return from_asset(cls, relative_path, **overrides)


@functools.cache
def stop_params() -> StopParams:
    """The packaged set (cached)."""
    return StopParams.from_asset()


@dataclass(frozen=True)
class SightDistance:
    """JTG D20 truck stopping sight distance by design-speed class (all rows unverified)."""

    design_speed: tuple[float, ...]  # [km/h]
    truck_level: tuple[float, ...]  # [m] the standard's table on the level
    running_speed: tuple[float, ...]  # [km/h]
    reaction_time: tuple[float, ...]  # [s]
    friction: tuple[float, ...]  # [-]
    unverified: bool = True

    @classmethod
    def from_asset(cls, relative_path: str = "envs/emergency_stop.toml") -> SightDistance:
        doc = load_toml(relative_path)["sight_distance"]
        names = ("design_speed", "truck_level", "running_speed", "reaction_time", "friction")
        rows = {k: tuple(float(x) for x in doc[k]["value"]) for k in names}
        if len({len(v) for v in rows.values()}) != 1:
            raise ValueError(f"{relative_path}: the [sight_distance] rows differ in length")
        return cls(**rows, unverified=bool(doc["unverified"]["value"]))

    def design_class(self, speed_kmh: float) -> float:
        """[km/h] the smallest design-speed class at or above ``speed_kmh`` (the fastest class
        above the table)."""
        speeds = sorted(self.design_speed)
        k = bisect.bisect_left(speeds, float(speed_kmh) - 1e-9)
        return speeds[min(k, len(speeds) - 1)]

    def _row(self, design_speed: float) -> int:
        try:
            return self.design_speed.index(float(design_speed))
        except ValueError:
            raise ValueError(
                f"design_speed must be one of the JTG classes {self.design_speed} "
                f"km/h, got {design_speed!r}"
            ) from None

    def reaction_time_for(self, design_speed: float) -> float:
        """[s] t of the class."""
        return self.reaction_time[self._row(design_speed)]

    def distance(self, design_speed: float, grade: float = 0.0) -> float:
        """[m] S = V t / 3.6 + V^2 / (254 (f + grade)) of the class ``design_speed`` [km/h] on
        ``grade`` (dz/ds, < 0 downhill); ``inf`` where the downgrade reaches the friction."""
        k = self._row(design_speed)
        v, t, f = self.running_speed[k], self.reaction_time[k], self.friction[k]
        if not math.isfinite(grade):
            raise ValueError(f"grade must be finite, got {grade!r}")
        d = f + grade
        return v * t / 3.6 + (v * v / (254.0 * d) if d > 0.0 else math.inf)


@functools.cache
def sight_distance() -> SightDistance:
    """The packaged JTG table (cached)."""
    return SightDistance.from_asset()


@dataclass(frozen=True, kw_only=True)
class StopResult:
    """One emergency stop (SI units; ``info["emergency_stop"]`` is :meth:`as_dict`)."""

    outcome: str  # one of OUTCOMES
    anti_lock: bool  # ABS on during the stop
    initial_speed: float  # [m/s]
    end_speed: float  # [m/s]
    duration: float  # [s] pedal to standstill (or to the end)
    stopping_distance: float  # [m] braking distance, pedal to standstill, along the path
    peak_deceleration: float  # [m/s^2] largest speed drop over peak_window
    mfdd: float  # [m/s^2] R13 mean fully developed deceleration (nan: not reached)
    wheel_lock_time: float  # [s] any wheel locked, above lock_report_speed
    max_locked_wheels: int  # most wheels locked at once, above lock_report_speed
    lateral_deviation: float  # [m] largest |lateral offset change| from the stop's start
    max_lane_offset: float | None  # [m] largest |offset| from the lane centre (env only)
    max_sideslip: float  # [rad] largest |body sideslip| above lock_report_speed
    drum_temperature_start: float  # [C] hottest drum at the start
    drum_temperature_end: float  # [C] hottest drum at standstill
    drum_temperature_rise: float  # [C] largest rise of any drum
    mean_drum_temperature_rise: float  # [C] over the drums
    fade_start: float  # [-] smallest lining-friction factor at the start
    brake_failed: bool  # a drum passed the failure temperature (at the end)
    abs_cycles: int  # ABS release events (summed over the wheels)
    grade: float  # [-] mean dz/ds over the stop (< 0 downhill)
    station: float | None  # [m] front axle at the pedal (env only)
    design_speed: float  # [km/h] JTG class judged against
    reaction_distance: float  # [m] v_0 t (JTG's t for the class)
    total_distance: float  # [m] reaction_distance + stopping_distance
    sight_distance: float  # [m] JTG truck stopping sight distance on ``grade``
    margin: float  # [m] sight_distance - total_distance (< 0: overrun)
    overrun: float  # [m] max(0, -margin); inf for a stop that never ended
    criterion_unverified: bool  # the JTG values are unverified

    def as_dict(self) -> dict:
        return asdict(self)


# ----------------------------------------------------------------------------- the manoeuvre
def _unwrap(target):
    from truckgym.envs.truck_env import TruckEnv
    from truckgym.envs.vehicle.vehicle import Vehicle

    if isinstance(target, Vehicle):
        return target, None
    env = getattr(target, "unwrapped", target)
    if isinstance(env, TruckEnv):
        if env.vehicle is None or getattr(env, "_episode", None) is None:
            raise ValueError("emergency_stop: reset the environment first")
        return env.vehicle, env
    raise ValueError(f"emergency_stop needs a Vehicle or a truck env, got {type(target).__name__}")


def emergency_stop(
    env_or_vehicle,
    at_station: float | None = None,
    *,
    anti_lock: bool | None = None,
    design_speed: float | None = None,
    params: StopParams | None = None,
) -> dict:
    """Run the emergency stop (module notes) and return its :class:`StopResult` as a dict.

    ``at_station``: an env's road station [m] (a bare vehicle: a distance [m]) to drive to at
    the current speed first; ``None`` brakes now. ``anti_lock``: ABS for the stop (``None``: as
    the vehicle is; the vehicle's setting is put back afterwards). ``design_speed`` [km/h]:
    the JTG class to judge by (default: the env road's design speed; a bare vehicle: the
    smallest class at or above the initial speed). The vehicle is left at standstill: an
    env's episode is over (reset it)."""
    vehicle, env = _unwrap(env_or_vehicle)
    p = stop_params() if params is None else params
    saved = vehicle.abs
    if anti_lock is not None:
        vehicle.set_anti_lock(bool(anti_lock))
    try:
        if env is not None:
            if at_station is not None:
                env._drive_to(float(at_station))
            _, result = env._run_emergency_stop(design_speed=design_speed, params=p)
            return result.as_dict()
        if at_station is not None:
            _cruise_distance(vehicle, float(at_station))
        return run_stop(vehicle, design_speed=design_speed, params=p)[1].as_dict()
    finally:
        vehicle.abs = saved


def _cruise_distance(vehicle, distance: float) -> None:
    """Drive a bare vehicle ``distance`` [m] on at its current speed (its cruise controller,
    steering held)."""
    from truckgym.envs.vehicle.driver import SpeedController
    from truckgym.envs.vehicle.vehicle import Controls

    if not 0.0 <= distance <= 1e5:
        raise ValueError(f"at_station must be a distance in [0, 1e5] m, got {distance!r}")
    s = vehicle.step(Controls())
    target, cruise, dt = s.speed, SpeedController(vehicle.config.driver), vehicle.dt
    done = s.speed * dt
    while done < distance:
        c = cruise.control(target, s.speed, dt)
        s = vehicle.step(Controls(c.throttle, c.brake, c.retarder))
        done += s.speed * dt


def run_stop(
    vehicle,
    *,
    steer=None,
    tick: int = 1,
    check=None,
    hook=None,
    steer0: float = 0.0,
    offset0: float | None = None,
    station: float | None = None,
    design_speed: float | None = None,
    params: StopParams | None = None,
):
    """The stop's physics loop and its measurement: ``(states, StopResult)``.

    ``steer(state) -> (steer, offset)`` is called every ``tick`` physics steps (an env's
    driver: its command [rad] and the lane offset [m]); without it the steering stays at
    ``steer0`` and the offset is the distance from the initial heading line. ``check(state,
    offset)`` may end the stop with an outcome (an env's rollover and lane departure);
    ``hook(state)`` sees every physics step (the env's ``on_substep``)."""
    from truckgym.envs.vehicle.vehicle import Controls

    p = stop_params() if params is None else params
    dt = vehicle.dt
    flat = vehicle.truck.state()
    start = vehicle.truck.base_state()
    pos0, rot0 = start[0], start[4]
    heading = rot0[:, 0].copy()
    heading[2] = 0.0
    heading /= np.linalg.norm(heading)
    left = np.array([-heading[1], heading[0], 0.0])
    from truckgym.envs.vehicle.truck import rotation_matrix

    v0 = float(rotation_matrix(flat[3:7])[:, 0] @ flat[7:10])
    vehicle.flush_heat()
    temp0 = vehicle.brakes.temperature
    fade0 = float(vehicle.brakes.fade_factor.min())
    cycles0 = vehicle.abs.releases if vehicle.abs is not None else 0
    base = 0.0 if offset0 is None else float(offset0)
    controls = Controls(brake=1.0, steer=steer0, neutral=True)
    states, offsets = [], [base]
    outcome = "timeout"
    n_max = max(1, round(p.max_time / dt))
    for i in range(n_max):
        s = vehicle.step(controls)
        states.append(s)
        if hook is not None:
            hook(s)
        if not (math.isfinite(s.speed) and abs(s.speed) < 60.0):
            outcome = "numerical"
            break
        if steer is not None:
            if (i + 1) % tick == 0:
                cmd, off = steer(s)
                offsets.append(off)
                controls = Controls(brake=1.0, steer=cmd, neutral=True)
        else:
            offsets.append(base + float((s.position - pos0) @ left))
        if check is not None:
            reason = check(s, offsets[-1])
            if reason is not None:
                outcome = reason
                break
        if abs(s.speed) < p.standstill_speed:
            outcome = "stopped"
            break
    vehicle.flush_heat()
    temp1 = vehicle.brakes.temperature
    cycles = (vehicle.abs.releases if vehicle.abs is not None else 0) - cycles0
    return states, _measure(
        states,
        v0,
        dt,
        p,
        pos0=pos0,
        heading=heading,
        offsets=offsets,
        base=base,
        temp0=temp0,
        temp1=temp1,
        fade0=fade0,
        outcome=outcome,
        vehicle=vehicle,
        cycles=cycles,
        station=station,
        design_speed=design_speed,
        env_offset=steer is not None,
    )


def _measure(
    states,
    v0,
    dt,
    p,
    *,
    pos0,
    heading,
    offsets,
    base,
    temp0,
    temp1,
    fade0,
    outcome,
    vehicle,
    cycles,
    station,
    design_speed,
    env_offset,
) -> StopResult:
    v = np.array([v0] + [s.speed for s in states])
    dist = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt)))  # [m] path
    n = len(states)
    w = max(1, round(p.peak_window / dt))
    peak = float(np.max((v[:-w] - v[w:]) / (w * dt))) if n > w else float((v[0] - v[-1]) / (n * dt))
    vb, ve = p.mfdd_start * v0, p.mfdd_end * v0
    mfdd = math.nan
    if v0 > 0.0 and v[-1] <= ve:
        # distances where the (falling) speed passes vb and ve, interpolated
        sb = float(np.interp(-vb, -v, dist))
        se = float(np.interp(-ve, -v, dist))
        if se > sb:
            mfdd = (vb * vb - ve * ve) / (2.0 * (se - sb))
    v_lock = p.lock_report_speed / 3.6
    lock_time, max_locked = 0.0, 0
    for s in states:
        if s.speed > v_lock:
            k = int(np.count_nonzero(s.tires.slip_ratio <= -p.lock_slip))
            if k:
                lock_time += dt
                max_locked = max(max_locked, k)
    offs = np.asarray(offsets)
    lateral = float(np.max(np.abs(offs - base)))
    end = states[-1].position
    grade = 0.0  # [-] dz/ds of the ground under the front axle, start to end
    if dist[-1] > 0.1:
        ground = vehicle.truck.ground
        if hasattr(ground, "height"):
            z = ground.height(np.array([pos0[0], end[0]]), np.array([pos0[1], end[1]]))
            grade = float((z[1] - z[0]) / dist[-1])
        else:
            grade = float((end[2] - pos0[2]) / dist[-1])
    sd = sight_distance()
    cls = sd.design_class(v0 * 3.6) if design_speed is None else float(design_speed)
    s_jtg = sd.distance(cls, grade)
    reaction = v0 * sd.reaction_time_for(cls)
    braking = float(dist[-1]) if outcome == "stopped" else math.inf
    total = reaction + braking
    margin = s_jtg - total
    return StopResult(
        outcome=outcome,
        anti_lock=vehicle.abs is not None,
        initial_speed=v0,
        end_speed=float(v[-1]),
        duration=n * dt,
        stopping_distance=float(dist[-1]),
        peak_deceleration=peak,
        mfdd=mfdd,
        wheel_lock_time=lock_time,
        max_locked_wheels=max_locked,
        lateral_deviation=lateral,
        max_lane_offset=float(np.max(np.abs(offs))) if env_offset else None,
        max_sideslip=max([abs(s.sideslip) for s in states if s.speed > v_lock], default=0.0),
        drum_temperature_start=float(temp0.max()),
        drum_temperature_end=float(temp1.max()),
        drum_temperature_rise=float(np.max(temp1 - temp0)),
        mean_drum_temperature_rise=float(np.mean(temp1 - temp0)),
        fade_start=fade0,
        brake_failed=bool(vehicle.brakes.failed),
        abs_cycles=int(cycles),
        grade=grade,
        station=station,
        design_speed=cls,
        reaction_distance=reaction,
        total_distance=total,
        sight_distance=s_jtg,
        margin=margin,
        overrun=max(0.0, -margin),
        criterion_unverified=sd.unverified,
    )
