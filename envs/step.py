"""One control step of the environments, reduced to what its consumers read.

A control step runs ``physics_hz / control_hz`` physics sub-steps (:meth:`TruckEnv._simulate`)
with the built-in :class:`Driver` ticking at its own rate. :func:`reduce_substeps` turns the
sub-steps' :class:`~truckgym.envs.vehicle.vehicle.VehicleState` records into one frozen
:class:`StepSummary`: the maxima the safety terms need (they must see the physics rate: a
0.1 s control step hides a wheel lift of a few physics steps), the seat samples the comfort
meter filters, the means the observation reports and the end-of-step state. The consumers are
small and know nothing of PyBullet: :class:`~truckgym.envs.episode.Episode` (metrics and
termination), :class:`~truckgym.envs.observation.ObservationBuilder` and
:func:`~truckgym.envs.reward.reward_terms`; a test builds a summary by hand.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True, kw_only=True)
class StepSummary:
    """One control step from its physics sub-steps (SI units, angles in rad).

    The step before is the start of this one: differences (``distance``, ``accel_long``, the
    pedal rates) are taken against the previous summary (at reset, :meth:`start`). A numerical
    step (a state outside the physics' range) has ``numerical`` set and otherwise carries the
    last valid step's values, so nothing downstream reads the broken state."""

    n: int  # physics sub-steps simulated (fewer than planned when the step ended numerical)
    dt: float  # [s] time simulated
    numerical: bool  # a state was NaN/inf or outside the range the physics accepts
    state: object  # the last sub-step's VehicleState
    seat: np.ndarray  # (n, 3) [m/s^2] seat accelerations (cab x, y, z), one row per sub-step
    ltr_axle: np.ndarray  # [-] largest |LTR| of each axle over the sub-steps
    lift: int  # physics steps in a row, up to the end of the step, with one side lifted
    sideslip: float  # [rad] largest |body sideslip| over the sub-steps
    roll: float  # [rad] largest |body roll| over the sub-steps
    accel_long: float  # [m/s^2] speed change over the step / dt
    accel_lat: float  # [m/s^2] mean lateral acceleration of the chassis CG, + left
    distance: float  # [m] front axle, along the road, during the step
    station: float  # [m] front axle at the end of the step
    offset: float  # [m] tandem reference from the lane centre at the end of the step, + left
    offset_max: float  # [m] largest |offset| at the driver's ticks during the step
    pedal: float  # [-] applied throttle minus service brake (end of step)
    retarder: float  # [-] applied endurance-brake level (end of step)
    pedal_rate: float  # [1/s] change of ``pedal`` over the step / dt
    retarder_rate: float  # [1/s] change of ``retarder`` over the step / dt
    #: the emergency stop run in this step (``info["emergency_stop"]``), else None
    emergency_stop: dict | None = None

    @classmethod
    def start(cls, state, station: float, offset: float) -> StepSummary:
        """The summary an episode starts from: the settled ``state`` at the front-axle
        ``station`` [m] with the tandem ``offset`` [m], nothing applied, nothing moving."""
        return cls(
            n=0,
            dt=0.0,
            numerical=False,
            state=state,
            seat=np.zeros((0, 3)),
            ltr_axle=np.abs(state.ltr_axle),
            lift=0,
            sideslip=abs(state.sideslip),
            roll=abs(state.roll),
            accel_long=0.0,
            accel_lat=0.0,
            distance=0.0,
            station=station,
            offset=offset,
            offset_max=abs(offset),
            pedal=0.0,
            retarder=0.0,
            pedal_rate=0.0,
            retarder_rate=0.0,
        )

    def numerical_end(self, n: int, dt: float) -> StepSummary:
        """This (last valid) summary marked as the end of a numerical step of ``n`` sub-steps
        lasting ``dt`` [s]."""
        return dataclasses.replace(self, n=n, dt=dt, numerical=True)

    @property
    def ltr_max(self) -> float:
        """[-] largest |LTR| of any axle during the step."""
        return float(self.ltr_axle.max())

    @property
    def brake_temperature(self) -> float:
        """[C] hottest drum at the end of the step."""
        return float(self.state.brake_temperature.max())

    def locked_fraction(self, lock_slip: float) -> float:
        """[-] share of the wheels with a braking slip beyond ``lock_slip`` (end of step)."""
        slip = self.state.tires.slip_ratio
        return int(np.count_nonzero(slip <= -lock_slip)) / len(slip)


def reduce_substeps(
    states,
    last: StepSummary,
    physics_hz: float,
    *,
    station: float,
    offset: float,
    offset_max: float,
    pedal: float,
    retarder: float,
) -> StepSummary:
    """The :class:`StepSummary` of the sub-step ``states`` that followed ``last``, simulated at
    ``physics_hz`` [Hz]; the driver's values at the end of the step: the front-axle ``station``
    [m], the tandem ``offset`` [m] and its largest magnitude ``offset_max`` [m] over the ticks,
    the applied ``pedal`` and ``retarder``. Non-finite seat accelerations make the step
    numerical (the comfort meter must never see them)."""
    n = len(states)
    dt = n / physics_hz  # [s]
    seat = np.array([r.seat_accel for r in states])
    if not np.isfinite(seat).all():
        return last.numerical_end(n, dt)
    s = states[-1]
    lift = last.lift  # physics steps in a row with one side fully lifted (|LTR| = 1)
    for r in states:
        lift = lift + 1 if abs(r.ltr) >= 1.0 else 0
    return StepSummary(
        n=n,
        dt=dt,
        numerical=False,
        state=s,
        seat=seat,
        ltr_axle=np.abs(np.array([r.ltr_axle for r in states])).max(axis=0),
        lift=lift,
        sideslip=max([abs(r.sideslip) for r in states]),
        roll=max([abs(r.roll) for r in states]),
        accel_long=(s.speed - last.state.speed) / dt,
        accel_lat=sum([r.accel_lat for r in states]) / n,
        distance=station - last.station,
        station=station,
        offset=offset,
        offset_max=offset_max,
        pedal=pedal,
        retarder=retarder,
        pedal_rate=(pedal - last.pedal) / dt,
        retarder_rate=(retarder - last.retarder) / dt,
    )


class Driver:
    """The environments' built-in driver: pure pursuit from the tandem centre (behind the
    steering rate limiter) and the cruise controller with the grade feed-forward at the front
    axle, both run every ``dt`` [s] (the episode's driver rate).

    ``follower`` is the road's :class:`~truckgym.envs.vehicle.driver.PathFollower`, ``limiter``
    the steering :class:`~truckgym.envs.vehicle.driver.RateLimiter`, ``cruise`` the vehicle's
    :class:`~truckgym.envs.vehicle.driver.SpeedController`, ``tables`` the road's
    :class:`~truckgym.envs.observation.RoadTables` (grade lookups) and ``tandem_x`` [m] the
    follower's reference behind the front axle (< 0)."""

    def __init__(self, follower, limiter, cruise, tables, tandem_x: float, dt: float):
        self.follower, self.limiter, self.cruise, self.tables = follower, limiter, cruise, tables
        self.tandem_x = tandem_x  # [m] < 0
        self.wheelbase = -tandem_x  # [m] front axle to the tandem centre
        self.dt = dt  # [s]

    def reset(self) -> None:
        self.follower.reset()
        self.limiter.reset(0.0)
        self.cruise.reset()

    def steer_from(self, pos, yaw: float, cos_pitch: float, speed: float) -> float:
        """[rad] the rate-limited steering command for the front axle at world ``pos`` [m] with
        heading ``yaw`` [rad] (the tandem point is projected with the body's ``cos_pitch``) at
        ``speed`` [m/s]."""
        d = self.tandem_x * cos_pitch
        x, y = float(pos[0]) + d * math.cos(yaw), float(pos[1]) + d * math.sin(yaw)
        return self.limiter.step(self.follower.steer(x, y, yaw, speed), self.dt)

    def steer(self, s) -> float:
        """[rad] the steering command after the physics step that gave ``s`` (a VehicleState)."""
        return self.steer_from(s.position, s.yaw, math.cos(s.pitch), s.speed)

    @property
    def station(self) -> float:
        """[m] the front axle's station on the road (the follower's, at its last tick)."""
        return self.follower.station + self.wheelbase

    @property
    def offset(self) -> float:
        """[m] the tandem reference from the lane centre at the last tick, + left."""
        return self.follower.lateral_error

    def pedals(
        self, target: float, speed: float, station: float, lever: float = 0.0
    ) -> tuple[float, float, float]:
        """(throttle, brake, retarder) of the cruise controller for ``target`` and ``speed``
        [m/s] with the grade feed-forward at the front axle's ``station`` [m]; the retarder
        level is at least ``lever`` in [0, 1] (the driver's endurance-brake lever: a floor on
        the controller's own retarder-first blend, which the controller does not plan with)."""
        c = self.cruise.control(target, speed, self.dt, grade=self.tables.grade_at(station))
        return c.throttle, c.brake, max(c.retarder, lever)


__all__ = ["Driver", "StepSummary", "reduce_substeps"]
