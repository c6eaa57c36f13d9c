"""How an episode of the truckgym environments starts, runs and ends.

:class:`EpisodeParams` (``assets/envs/episode.toml``) holds the start station, the rate of the
built-in driver and the termination thresholds; :func:`termination` applies them to a control
step's :class:`~truckgym.envs.step.StepSummary`, and :class:`Episode` keeps the episode's
limits and running metrics. The reasons, in the order they are checked (the first that holds
names the end):

* ``"numerical"`` - a state is NaN/inf or outside the range the physics accepts (|speed| above
  ``numerical_speed_limit``), or a vehicle layer rejected its inputs;
* ``"rollover"`` - every wheel of one side off the road (|LTR| = 1) for ``rollover_lift_time``,
  or a body roll beyond ``rollover_roll_angle``;
* ``"lane_departure"`` - the tandem reference farther than ``lane_departure_fraction`` lane widths
  from the travel-lane centre;
* ``"brake_failure"`` - a drum passed the failure temperature (the brakes' latched flag);
* ``"runaway"`` - speed above ``runaway_speed``;
* ``"end"`` - the front axle within ``end_margin`` of the road's end (the only success);
* ``"emergency_stop"`` - the env's ``emergency_stop_at`` option ran the emergency stop
  (:mod:`~truckgym.envs.emergency`) in this step and none of the failures above holds (set by
  the env, not by :func:`termination`; not a failure: the reward charges an overrun instead).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from truckgym.envs.metrics.iso2631 import ComfortMeter, comfort_label
from truckgym.envs.metrics.safety import SafetyAccumulator
from truckgym.envs.params import check_fields_finite, check_positive, from_asset, unit

if TYPE_CHECKING:
    from truckgym.envs.step import StepSummary

#: termination reasons that are failures (the reward's failure penalty is paid on them)
FAILURES = ("numerical", "rollover", "lane_departure", "brake_failure", "runaway")
#: every value ``info["termination"]`` can take on a terminated step
REASONS = (*FAILURES, "end", "emergency_stop")


@dataclass(frozen=True)
class EpisodeParams:
    """Start, driver rate and termination thresholds (``assets/envs/episode.toml``)."""

    start_station: float = field(metadata=unit("m", "front axle station at reset"))
    settle_time: float = field(metadata=unit("s", "coasted at reset before the episode"))
    driver_rate: float = field(metadata=unit("Hz", "path follower / cruise controller rate"))
    rollover_lift_time: float = field(metadata=unit("s", "one side lifted this long: rollover"))
    rollover_roll_angle: float = field(metadata=unit("deg", "body roll that is a rollover"))
    lane_departure_fraction: float = field(metadata=unit("-", "offset / lane width"))
    runaway_speed: float = field(metadata=unit("km/h", "speed that is a runaway"))
    end_margin: float = field(metadata=unit("m", "front axle this far from the end: done"))
    numerical_speed_limit: float = field(metadata=unit("m/s", "valid range of the physics"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_positive(self, *self.__dataclass_fields__)
        if not self.runaway_speed / 3.6 < self.numerical_speed_limit:
            raise ValueError(
                "EpisodeParams.runaway_speed must be below numerical_speed_limit, got "
                f"{self.runaway_speed!r} km/h and {self.numerical_speed_limit!r} m/s"
            )

    @classmethod
    def from_asset(cls, relative_path: str = "envs/episode.toml", **overrides) -> EpisodeParams:
        return from_asset(cls, relative_path, **overrides)


@functools.cache
def episode_params() -> EpisodeParams:
    """The packaged set (cached)."""
    return EpisodeParams.from_asset()


def termination(episode: Episode, s: StepSummary) -> str | None:
    """The reason the episode ends after the control step ``s``, or ``None``: the first of
    :data:`REASONS` (module notes) that holds. The step's maxima decide (roll, lane offset,
    the lift time up to its end), so an excursion between two control steps is not missed."""
    p = episode.params
    if s.numerical:
        return "numerical"
    # the lift time is a whole number of physics steps: the tolerance absorbs its rounding
    lift_time = s.lift / episode.physics_hz  # [s]
    if lift_time >= p.rollover_lift_time - 1e-9 or abs(s.roll) >= math.radians(
        p.rollover_roll_angle
    ):
        return "rollover"
    if abs(s.offset_max) > p.lane_departure_fraction * episode.lane_width:
        return "lane_departure"
    if s.state.brake_failed:
        return "brake_failure"
    if s.state.speed > p.runaway_speed / 3.6:
        return "runaway"
    if episode.road_length - s.station <= p.end_margin:
        return "end"
    return None


class Episode:
    """One episode as the step's consumers see it (a new one every reset).

    Its limits: the road's ``road_length`` and ``lane_width`` [m] (the lane-departure offset
    follows), ``downhill`` (start, end) stations [m] of the longest descent or ``None``, the
    brakes' fade limit ``brake_limit`` and ``brake_failure`` temperature [C]. Its running
    metrics, updated by :meth:`add` once per control step: the seat's ISO 2631-1 values
    (``comfort``, a :class:`~truckgym.envs.metrics.iso2631.ComfortMeter` built with
    ``running_chunks``, the control steps of its running window; reset here; its values after
    each step are ``a_w``, ``a_v`` and ``a_w_1s``), the safety maxima (``safety``, a
    :class:`~truckgym.envs.metrics.safety.SafetyAccumulator` fed the steps' reduced maxima),
    and the trip (time, distance, speeds). ``reason`` is how it ended (``None`` while it
    runs): the env sets it from :func:`termination`, the reward reads it."""

    def __init__(
        self,
        params: EpisodeParams,
        *,
        road_length: float,
        lane_width: float,
        downhill: tuple[float, float] | None,
        brake_limit: float,
        brake_failure: float,
        comfort: ComfortMeter,
        n_wheels: int,
        physics_hz: float,
        n_brakes: int | None = None,
    ) -> None:
        self.params = params
        self.road_length = road_length  # [m]
        self.lane_width = lane_width  # [m]
        self.departure_offset = params.lane_departure_fraction * lane_width  # [m]
        self.downhill = downhill  # [m] (start, end) stations of the longest descent, or None
        self.brake_limit, self.brake_failure = brake_limit, brake_failure  # [C]
        self.physics_hz = physics_hz  # [Hz]
        comfort.reset()
        self.comfort = comfort
        self._seat()
        # drums: one per wheel unless told (the step's brake temperatures, one per drum)
        self.safety = SafetyAccumulator(
            1.0 / physics_hz,
            n_wheels=n_wheels,
            track_lateral_offset=False,
            n_brakes=n_wheels if n_brakes is None else n_brakes,
            brake_temperature_limit=brake_limit,
        )
        self.reason: str | None = None
        # the hottest drum outside the emergency stop's own step, and whether this step is the
        # first to pass brake_limit there (the stop heats drums by design; the slope table's
        # brake criterion leaves its step out too)
        self.hottest_drive: float | None = None  # [C] None before the first such step
        self.brake_limit_passed_now = False
        self.time = 0.0  # [s]
        self.distance = 0.0  # [m] along the road (front axle)
        self.max_speed = 0.0  # [m/s]
        self._down_distance = 0.0  # [m]
        self._down_time = 0.0  # [s]

    @property
    def failed(self) -> bool:
        """True once the episode ended in one of the :data:`FAILURES`."""
        return self.reason in FAILURES

    def add(self, s: StepSummary) -> None:
        """One (not numerical) control step: the seat samples to the comfort meter, the maxima
        to the safety accumulator, the step's time, distance and speed to the trip."""
        seat = s.seat
        self.comfort.update_chunk(seat[:, 0], seat[:, 1], seat[:, 2])
        self._seat()
        self.safety.update_reduced(
            s.n,
            ltr_axle=s.ltr_axle,
            sideslip=s.sideslip,
            roll=s.roll,
            brake_temperature=s.state.brake_temperature,
        )
        self.brake_limit_passed_now = False
        if s.emergency_stop is None:
            hottest, before = s.brake_temperature, self.hottest_drive
            self.brake_limit_passed_now = hottest > self.brake_limit and (
                before is None or before <= self.brake_limit
            )
            self.hottest_drive = hottest if before is None else max(before, hottest)
        self.time += s.dt
        self.distance += s.distance
        self.max_speed = max(self.max_speed, s.state.speed)
        if self.downhill is not None and self.downhill[0] <= s.station <= self.downhill[1]:
            self._down_distance += s.distance
            self._down_time += s.dt

    def _seat(self) -> None:
        """The comfort meter's values after the last step, read once for every consumer: the
        seat's ``a_w`` per axis, the total value ``a_v`` of the episode so far and ``a_w_1s``,
        the total value of the running r.m.s. over the last second of control steps [m/s^2]."""
        c = self.comfort
        self.a_w, self.a_v, self.a_w_1s = c.a_w, c.a_v, c.a_v_running

    @property
    def mean_downhill_speed(self) -> float | None:
        """[m/s] distance over time while the front axle was on the descent (None: not yet)."""
        return self._down_distance / self._down_time if self._down_time > 0.0 else None

    def metrics(self) -> dict:
        """The episode so far (``info["metrics"]``): the ISO 2631-1 seat values of the comfort
        meter (``a_w`` per axis, the comfort total value ``a_v`` [m/s^2]), the safety maxima
        and the trip."""
        a_v = self.a_v
        ltr = self.safety.max_abs_ltr_axle
        return {
            "a_w": self.a_w,  # [m/s^2] seat x, y, z
            "a_v": a_v,  # [m/s^2] total value (comfort factors)
            "comfort_label": comfort_label(a_v),
            "max_ltr": float(np.max(ltr)),
            "max_ltr_axle": ltr,  # front to rear
            "max_sideslip": self.safety.max_abs_sideslip,  # [rad]
            "max_brake_temperature": self.safety.max_brake_temperature,  # [C]
            # [C] the same without the emergency stop's step (the descent's own heat)
            "max_brake_temperature_drive": (
                self.safety.max_brake_temperature
                if self.hottest_drive is None
                else self.hottest_drive
            ),
            "mean_downhill_speed": self.mean_downhill_speed,  # [m/s] or None
            "mean_speed": self.distance / self.time if self.time > 0.0 else 0.0,  # [m/s]
            "max_speed": self.max_speed,  # [m/s]
            "distance": self.distance,  # [m]
            "time": self.time,  # [s]
        }


__all__ = [
    "FAILURES",
    "REASONS",
    "Episode",
    "EpisodeParams",
    "episode_params",
    "termination",
]
