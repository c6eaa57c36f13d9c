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
    safety_brake_limit = -w_L  (once, the first step whose hottest drum passes T_lim, outside
                                the emergency stop's own step)
    safety_wheel_lock = -w_k  dt  (wheels with slip <= -lock_slip) / 6
    safety_failure    = -w_f                                          (once, on a failure end)
    emergency_stop    = -w_x  min(1, overrun / S_jtg)     (once, on the emergency-stop step)
    smoothness        = -w_s  dt  ((dp/dt)^2 + (dr/dt)^2) / rate_ref^2   (applied pedal, retarder)

:func:`reward_terms` is pure: a control step's :class:`~truckgym.envs.step.StepSummary` and its
:class:`~truckgym.envs.episode.Episode` (lane-departure offset, brake limits, running seat a_w,
the end) in, a dict in :data:`TERM_FUNCTIONS` order out (the built-in :data:`TERMS`, then any
added with :func:`register_reward_term`); the reward is ``sum(terms.values())``. Each term is
one function of :data:`TERM_FUNCTIONS`. Weights and scales: :class:`RewardWeights`
(``assets/envs/reward.toml``, the reasoning in ``docs/envs.md``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from truckgym.envs.params import check_fields_finite, check_nonnegative, check_positive, from_asset
from truckgym.envs.params import unit as _unit

if TYPE_CHECKING:
    from truckgym.envs.episode import Episode
    from truckgym.envs.step import StepSummary

_WEIGHTS = (
    "progress",
    "time",
    "comfort",
    "ltr",
    "sideslip",
    "lane",
    "brake",
    "brake_limit",
    "wheel_lock",
    "failure",
    "emergency_stop",
    "smoothness",
)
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
    brake_limit: float = field(metadata=_unit("-", "once, the hottest drum first past T_lim"))
    wheel_lock: float = field(metadata=_unit("1/s", "per second with all wheels locked"))
    lock_slip: float = field(metadata=_unit("-", "braking slip that counts as locked"))
    failure: float = field(metadata=_unit("-", "once, on a failure end"))
    emergency_stop: float = field(metadata=_unit("-", "once, a stop overrunning by S_jtg"))
    smoothness: float = field(metadata=_unit("1/s", "per second at pedal_rate_reference"))
    pedal_rate_reference: float = field(metadata=_unit("1/s", "pedal rate scale"))
    #: the weights of the terms registered with a ``default_weight``, by term name (those
    #: defaults unless given; not in ``reward.toml``): a term reads ``w.extra[name]``
    extra: dict[str, float] = field(default_factory=dict, hash=False)

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_nonnegative(self, *_WEIGHTS)
        check_positive(self, *_SCALES)
        object.__setattr__(self, "extra", _extra_weights(self.extra))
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
        known = {f.name for f in dataclasses.fields(cls)} - {"extra"} | set(TERM_WEIGHTS)
        unknown = sorted(set(value) - known)
        if unknown:
            raise ValueError(f"{name} has unknown fields {unknown}; known: {sorted(known)}")
        for k, v in value.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"{name}[{k!r}] must be a number, got {v!r}")
        given = {k: float(v) for k, v in value.items() if k not in TERM_WEIGHTS}
        extra = {k: float(v) for k, v in value.items() if k in TERM_WEIGHTS}
        try:
            return cls.from_asset(**given, **({"extra": extra} if extra else {}))
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from exc


# One function per term: (weights, step summary, episode) -> its value. A built-in term is a
# function here, registered below, and its weight in RewardWeights (and reward.toml); a term
# from outside the package is register_reward_term(name, function, default_weight).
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


def safety_brake_limit(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    """GSRS's limit is a yes-or-no criterion (the drums at the bottom below 260 C), so passing
    it is an event, paid once: the quadratic ``safety_brake`` alone is nearly free a few
    degrees above the limit, where a policy would settle (docs/envs.md, "Rewards")."""
    return -w.brake_limit if e.brake_limit_passed_now else 0.0


def safety_wheel_lock(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    return -w.wheel_lock * s.dt * s.locked_fraction(w.lock_slip)


def safety_failure(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    return -w.failure if e.failed else 0.0


def emergency_stop(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    """The env's ``emergency_stop_at`` stop (``s.emergency_stop``, in the step that ran it):
    its overrun of the JTG truck stopping sight distance, as a fraction of it, capped at 1 (a
    stop that timed out overruns by everything; one that ended in a failure pays that)."""
    r = s.emergency_stop
    if r is None or r["outcome"] in ("rollover", "lane_departure", "numerical"):
        return 0.0  # no stop here, or one that ended in a failure: the failure term pays
    over = r["overrun"]
    if over <= 0.0:
        return 0.0
    return -w.emergency_stop * (
        min(1.0, over / r["sight_distance"]) if math.isfinite(over) else 1.0
    )


def smoothness(w: RewardWeights, s: StepSummary, e: Episode) -> float:
    r2 = w.pedal_rate_reference * w.pedal_rate_reference
    p, r = s.pedal_rate, s.retarder_rate
    return -w.smoothness * s.dt * (p * p + r * r) / r2


TermFunction = Callable[[RewardWeights, "StepSummary", "Episode"], float]
#: term name -> its function, in the order of ``info["reward_terms"]`` (the registry of
#: :func:`register_reward_term`; the built-in terms are registered below like any other)
TERM_FUNCTIONS: dict[str, TermFunction] = {}
#: term name -> default weight, for the terms registered with one (``RewardWeights.extra``)
TERM_WEIGHTS: dict[str, float] = {}


def register_reward_term(
    name: str, function: TermFunction, default_weight: float | None = None
) -> None:
    """Add the reward term ``name``: ``function(weights, summary, episode) -> float`` is its
    value on every control step (0 on a numerical one), in ``info["reward_terms"][name]`` after
    the terms registered before it, and part of the reward. ``default_weight`` (>= 0): the
    term's weight, ``weights.extra[name]`` inside ``function``, changed with the env's
    ``reward_weights={name: value}``; None for a term that reads only :class:`RewardWeights`
    fields (the built-ins). Register before the env is made. ``ValueError`` naming a bad or
    taken ``name``, a ``function`` that is not callable or a bad ``default_weight``."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"name must be an identifier such as 'my_term', got {name!r}")
    if name in TERM_FUNCTIONS:
        raise ValueError(f"name {name!r} is taken: the terms are {tuple(TERM_FUNCTIONS)}")
    if not callable(function):
        raise ValueError(
            f"function must be callable as function(weights, summary, episode), got {function!r}"
        )
    if default_weight is not None:
        if name in {f.name for f in dataclasses.fields(RewardWeights)}:
            raise ValueError(f"name {name!r} is a RewardWeights field: choose another")
        if (
            isinstance(default_weight, bool)
            or not isinstance(default_weight, (int, float))
            or not math.isfinite(default_weight)
            or default_weight < 0.0
        ):
            raise ValueError(
                f"default_weight must be a finite number >= 0 or None, got {default_weight!r}"
            )
        TERM_WEIGHTS[name] = float(default_weight)
    TERM_FUNCTIONS[name] = function


def _extra_weights(given: Mapping[str, float]) -> dict[str, float]:
    """``RewardWeights.extra``: the registered terms' default weights, updated by ``given``."""
    if not isinstance(given, Mapping):
        raise ValueError(
            f"RewardWeights.extra must be a mapping of term names to weights, got "
            f"{type(given).__name__}"
        )
    unknown = sorted(set(given) - set(TERM_WEIGHTS))
    if unknown:
        raise ValueError(
            f"RewardWeights.extra has unknown terms {unknown}; terms with a weight: "
            f"{sorted(TERM_WEIGHTS)}"
        )
    out = dict(TERM_WEIGHTS)
    for k, v in given.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ValueError(f"RewardWeights.extra[{k!r}] must be a finite number >= 0, got {v!r}")
        out[k] = float(v)
    return out


for _f in (
    progress,
    time,
    comfort,
    safety_ltr,
    safety_sideslip,
    safety_lane,
    safety_brake,
    safety_brake_limit,
    safety_wheel_lock,
    safety_failure,
    emergency_stop,
    smoothness,
):
    register_reward_term(_f.__name__, _f)
del _f
#: names of the built-in reward terms (``TERM_FUNCTIONS`` holds the registered ones)
TERMS = tuple(TERM_FUNCTIONS)


def reward_terms(w: RewardWeights, s: StepSummary, e: Episode) -> dict[str, float]:
    """The named terms of the control step ``s`` of episode ``e`` (its lane-departure offset,
    brake limits, running seat a_w and end); the reward is their sum. A numerical step earns
    nothing but the failure penalty: its physics is not to be judged."""
    if s.numerical:
        return {name: -w.failure if name == "safety_failure" else 0.0 for name in TERM_FUNCTIONS}
    return {name: f(w, s, e) for name, f in TERM_FUNCTIONS.items()}


def total(terms: Mapping[str, float]) -> float:
    """The reward: the sum of the terms, in their order."""
    return float(sum(terms.values()))


__all__ = [
    "TERMS",
    "TERM_FUNCTIONS",
    "TERM_WEIGHTS",
    "RewardWeights",
    "register_reward_term",
    "reward_terms",
    "total",
]
