"""How an episode of the truckgym environments starts, runs and ends.

:class:`EpisodeParams` (``assets/envs/episode.toml``) holds the start station, the rate of the
built-in driver and the termination thresholds; :func:`termination_reason` applies them. The
reasons, in the order they are checked (the first that holds names the end):

* ``"numerical"`` - a state is NaN/inf or outside the range the physics accepts (|speed| above
  ``numerical_speed_limit``), or a vehicle layer rejected its inputs;
* ``"rollover"`` - every wheel of one side off the road (|LTR| = 1) for ``rollover_lift_time``,
  or a body roll beyond ``rollover_roll_angle``;
* ``"lane_departure"`` - the tandem reference farther than ``lane_departure_fraction`` lane widths
  from the travel-lane centre;
* ``"brake_failure"`` - a drum passed the failure temperature (the brakes' latched flag);
* ``"runaway"`` - speed above ``runaway_speed``;
* ``"end"`` - the front axle within ``end_margin`` of the road's end (the only success).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from truckgym.envs.metrics.iso2631 import comfort_label
from truckgym.envs.params import check_fields_finite, check_positive, from_asset, unit

#: termination reasons that are failures (the reward's failure penalty is paid on them)
FAILURES = ("numerical", "rollover", "lane_departure", "brake_failure", "runaway")
#: every value ``info["termination"]`` can take on a terminated step
REASONS = (*FAILURES, "end")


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


def termination_reason(
    p: EpisodeParams,
    *,
    numerical: bool,
    lift_time: float,
    roll: float,
    offset: float,
    lane_width: float,
    brake_failed: bool,
    speed: float,
    distance_to_go: float,
) -> str | None:
    """The reason the episode ends after this control step, or ``None``.

    ``lift_time`` [s] one side has been fully lifted (consecutively, up to now), ``roll`` [rad]
    the largest |body roll| of the step, ``offset`` [m] the largest |lateral offset| of the
    tandem from the lane centre, ``lane_width`` [m], ``speed`` [m/s] at the end of the step,
    ``distance_to_go`` [m] of the front axle to the road's end."""
    if numerical:
        return "numerical"
    # lift_time is a whole number of physics steps: the tolerance absorbs its rounding
    if lift_time >= p.rollover_lift_time - 1e-9 or abs(roll) >= math.radians(
        p.rollover_roll_angle
    ):
        return "rollover"
    if abs(offset) > p.lane_departure_fraction * lane_width:
        return "lane_departure"
    if brake_failed:
        return "brake_failure"
    if speed > p.runaway_speed / 3.6:
        return "runaway"
    if distance_to_go <= p.end_margin:
        return "end"
    return None


class EpisodeStats:
    """Running episode metrics, updated once per control step (maxima of the physics-rate
    quantities are taken by the env over the step's records before they are added here)."""

    def __init__(self, downhill: tuple[float, float] | None):
        self.downhill = downhill  # [m] (start, end) stations of the longest descent, or None
        self.time = 0.0  # [s]
        self.distance = 0.0  # [m] along the road (front axle)
        self.max_ltr_axle = np.zeros(3)  # [-] largest |LTR| per axle
        self.max_sideslip = 0.0  # [rad]
        self.max_brake_temperature = -math.inf  # [C]
        self.max_speed = 0.0  # [m/s]
        self._down_distance = 0.0  # [m]
        self._down_time = 0.0  # [s]

    def add(self, dt: float, distance: float, station: float, ltr_axle, sideslip: float,
            brake_temperature: float, speed: float) -> None:  # fmt: skip
        """One control step of ``dt`` [s]: ``distance`` [m] travelled to front-axle ``station``
        [m], per-axle |LTR| maxima, |sideslip| maximum [rad], hottest drum [C], speed [m/s]."""
        self.time += dt
        self.distance += distance
        np.maximum(self.max_ltr_axle, ltr_axle, out=self.max_ltr_axle)
        self.max_sideslip = max(self.max_sideslip, sideslip)
        self.max_brake_temperature = max(self.max_brake_temperature, brake_temperature)
        self.max_speed = max(self.max_speed, speed)
        if self.downhill is not None and self.downhill[0] <= station <= self.downhill[1]:
            self._down_distance += distance
            self._down_time += dt

    @property
    def mean_downhill_speed(self) -> float | None:
        """[m/s] distance over time while the front axle was on the descent (None: not yet)."""
        return self._down_distance / self._down_time if self._down_time > 0.0 else None

    def metrics(self, a_w: tuple[float, float, float], a_v: float) -> dict:
        """The episode so far: the ISO 2631-1 seat values of the env's comfort meter (``a_w``
        per axis and the comfort total value ``a_v`` [m/s^2]) and the safety maxima."""
        return {
            "a_w": a_w,  # [m/s^2] seat x, y, z
            "a_v": a_v,  # [m/s^2] total value (comfort factors)
            "comfort_label": comfort_label(a_v),
            "max_ltr": float(self.max_ltr_axle.max()),
            "max_ltr_axle": tuple(self.max_ltr_axle.tolist()),  # front, middle, rear
            "max_sideslip": self.max_sideslip,  # [rad]
            "max_brake_temperature": self.max_brake_temperature,  # [C]
            "mean_downhill_speed": self.mean_downhill_speed,  # [m/s] or None
            "mean_speed": self.distance / self.time if self.time > 0.0 else 0.0,  # [m/s]
            "max_speed": self.max_speed,  # [m/s]
            "distance": self.distance,  # [m]
            "time": self.time,  # [s]
        }


__all__ = [
    "FAILURES",
    "REASONS",
    "EpisodeParams",
    "EpisodeStats",
    "episode_params",
    "termination_reason",
]
