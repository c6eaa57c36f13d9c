"""The reward of the truckgym environments as named terms that sum to it.

Per control step of ``dt`` seconds (every rate term is "per second" times ``dt``, so an
episode's return does not depend on the control rate)::

    progress          =  w_p  ds / v_ref                       (ds: metres along the road)
    time              = -w_t  dt                               (the value of travel time)
    comfort           = -w_c  dt  max(0, a_w,1s / a_0 - 1)^2   (ISO 2631-1 seat, 1 s r.m.s.)
    safety_ltr        = -w_l  dt  LTR_max^2                    (largest axle |LTR| in the step)
    safety_sideslip   = -w_b  dt  (beta_max / beta_ref)^2
    safety_lane       = -w_e  dt  (e_max / e_departure)^2
    safety_brake      = -w_T  dt  (max(0, T_max - T_lim) / (T_fail - T_lim))^2
    safety_wheel_lock = -w_k  dt  (wheels with slip <= -lock_slip) / 6
    safety_failure    = -w_f                                          (once, on a failure end)
    smoothness        = -w_s  dt  ((dp/dt)^2 + (dr/dt)^2) / rate_ref^2   (applied pedal, retarder)

:func:`reward_terms` is pure: a control step's :class:`~truckgym.envs.step.StepSummary` and its
:class:`~truckgym.envs.episode.Episode` (lane-departure offset, brake limits, running seat a_w,
the end) in, a dict in :data:`TERMS` order out; the reward is ``sum(terms.values())``. Each term
is one function of :data:`TERM_FUNCTIONS`. Weights and scales: :class:`RewardWeights`
(``assets/envs/reward.toml``, the reasoning in ``docs/envs.md``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from truckgym.envs.params import check_fields_finite, check_nonnegative, check_positive, from_asset
from truckgym.envs.params import unit as _unit

if TYPE_CHECKING:
    from truckgym.envs.episode import Episode
    from truckgym.envs.step import StepSummary

_WEIGHTS = ("progress", "time", "comfort", "ltr", "sideslip", "lane", "brake", "wheel_lock",
            "failure", "smoothness")  # fmt: skip
_SCALES = ("reference_speed", "comfort_threshold", "sideslip_reference", "pedal_rate_reference")


@dataclass(frozen=True, kw_only=True)
class RewardWeights:
    """Weights (>= 0) and scales (> 0) of the reward terms (``assets/envs/reward.toml``)."""

    progress: float = field(metadata=_unit("1/s", "per second at reference_speed"))
    reference_speed: float = field(metadata=_unit("km/h", "speed of one unit of progress"))
    time: float = field(metadata=_unit("1/s", "per second of travel"))
    comfort: float = field(metadata=_unit("1/s", "per second at twice the threshold"))
    comfort_threshold: float = field(metadata=_unit("m/s^2", "a_w the comfort term starts at"))
    ltr: float = field(metadata=_unit("1/s", "per second at |LTR| = 1"))
    sideslip: float = field(metadata=_unit("1/s", "per second at sideslip_reference"))
    sideslip_reference: float = field(metadata=_unit("deg", "sideslip scale"))
    lane: float = field(metadata=_unit("1/s", "per second at the lane-departure offset"))
    brake: float = field(metadata=_unit("1/s", "per second at the failure temperature"))
    wheel_lock: float = field(metadata=_unit("1/s", "per second with all wheels locked"))
    lock_slip: float = field(metadata=_unit("-", "braking slip that counts as locked"))
    failure: float = field(metadata=_unit("-", "once, on a failure end"))
    smoothness: float = field(metadata=_unit("1/s", "per second at pedal_rate_reference"))
    pedal_rate_reference: float = field(metadata=_unit("1/s", "pedal rate scale"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_nonnegative(self, *_WEIGHTS)
        check_positive(self, *_SCALES)
        if not 0.0 < self.lock_slip <= 1.0:
            raise ValueError(f"RewardWeights.lock_slip must be in (0, 1], got {self.lock_slip!r}")

    @classmethod
    def from_asset(cls, relative_path: str = "envs/reward.toml", **overrides) -> RewardWeights:
        return from_asset(cls, relative_path, **overrides)

    @classmethod
    def coerce(cls, value, name: str = "reward_weights") -> RewardWeights:
        """``None`` (the packaged defaults), a :class:`RewardWeights`, or a mapping of fields to
        override in the defaults; an unknown field or a bad value raises naming it."""
        if value is None:
            return cls.from_asset()
        if isinstance(value, cls):
            return value
        if not isinstance(value, Mapping):
            raise ValueError(
                f"{name} must be a RewardWeights, a mapping of its fields or None, got "
                f"{type(value).__name__}"
            )
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(value) - known)
        if unknown:
            raise ValueError(f"{name} has unknown fields {unknown}; known: {sorted(known)}")
        for k, v in value.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"{name}[{k!r}] must be a number, got {v!r}")
        try:
            return cls.from_asset(**{k: float(v) for k, v in value.items()})
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from exc


# One function per term: (weights, step summary, episode) -> its value. Adding a term is a
# function here, its entry in TERM_FUNCTIONS and its weight in RewardWeights (and reward.toml).
def progress(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    return w.progress * s.distance / (w.reference_speed / 3.6)


def time(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    return -w.time * s.dt


def comfort(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    excess = max(0.0, e.a_w_1s / w.comfort_threshold - 1.0)
    return -w.comfort * s.dt * excess * excess


def safety_ltr(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    ltr = s.ltr_max
    return -w.ltr * s.dt * ltr * ltr


def safety_sideslip(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    beta = s.sideslip / math.radians(w.sideslip_reference)
    return -w.sideslip * s.dt * beta * beta


def safety_lane(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    lane = s.offset_max / e.departure_offset
    return -w.lane * s.dt * lane * lane


def safety_brake(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    hot = max(0.0, s.brake_temperature - e.brake_limit) / (e.brake_failure - e.brake_limit)
    return -w.brake * s.dt * hot * hot


def safety_wheel_lock(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    return -w.wheel_lock * s.dt * s.locked_fraction(w.lock_slip)


def safety_failure(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    return -w.failure if e.failed else 0.0


def smoothness(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    r2 = w.pedal_rate_reference * w.pedal_rate_reference
    p, r = s.pedal_rate, s.retarder_rate
    return -w.smoothness * s.dt * (p * p + r * r) / r2


#: each term's function, in the order of :data:`TERMS`
TERM_FUNCTIONS = {f.__name__: f for f in (progress, time, comfort, safety_ltr, safety_sideslip,
                                          safety_lane, safety_brake, safety_wheel_lock,
                                          safety_failure, smoothness)}  # fmt: skip
#: names of the reward terms, in the order of ``info["reward_terms"]``
TERMS = tuple(TERM_FUNCTIONS)


def reward_terms(w: RewardWeights, s: StepSummary, e: Episode) -> dict[str, float]:
    """The named terms of the control step ``s`` of episode ``e`` (its lane-departure offset,
    brake limits, running seat a_w and end); the reward is their sum. A numerical step earns
    nothing but the failure penalty: its physics is not to be judged."""
    if s.numerical:
        return {name: -w.failure if name == "safety_failure" else 0.0 for name in TERMS}
    return {name: f(w, s, e) for name, f in TERM_FUNCTIONS.items()}


def total(terms: Mapping[str, float]) -> float:
    """The reward: the sum of the terms, in their order."""
    return float(sum(terms.values()))


__all__ = ["TERMS", "TERM_FUNCTIONS", "RewardWeights", "reward_terms", "total"]
