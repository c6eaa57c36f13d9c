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

:func:`reward_terms` is pure: plain floats in, a dict in :data:`TERMS` order out; the reward is
``sum(terms.values())``. Weights and scales: :class:`RewardWeights`
(``assets/envs/reward.toml``, the reasoning in ``docs/envs.md``).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from truckgym.envs.params import check_fields_finite, check_nonnegative, check_positive, from_asset
from truckgym.envs.params import unit as _unit

#: names of the reward terms, in the order of ``info["reward_terms"]``
TERMS = (
    "progress",
    "time",
    "comfort",
    "safety_ltr",
    "safety_sideslip",
    "safety_lane",
    "safety_brake",
    "safety_wheel_lock",
    "safety_failure",
    "smoothness",
)
_WEIGHTS = ("progress", "time", "comfort", "ltr", "sideslip", "lane", "brake", "wheel_lock",
            "failure", "smoothness")  # fmt: skip
_SCALES = ("reference_speed", "comfort_threshold", "sideslip_reference", "pedal_rate_reference")


@dataclass(frozen=True)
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


def reward_terms(
    w: RewardWeights,
    *,
    dt: float,
    distance: float,
    a_w: float,
    ltr: float,
    sideslip: float,
    offset: float,
    departure_offset: float,
    brake_temperature: float,
    brake_limit: float,
    brake_failure: float,
    locked_fraction: float,
    pedal_rate: float,
    retarder_rate: float,
    failed: bool,
) -> dict[str, float]:
    """The named terms of one control step (units as in the module docstring: ``dt`` [s],
    ``distance`` [m], ``a_w`` [m/s^2], ``sideslip`` [rad], offsets [m], temperatures [C],
    rates [1/s]); the reward is their sum."""
    comfort = max(0.0, a_w / w.comfort_threshold - 1.0)
    beta = sideslip / math.radians(w.sideslip_reference)
    lane = offset / departure_offset
    hot = max(0.0, brake_temperature - brake_limit) / (brake_failure - brake_limit)
    r2 = w.pedal_rate_reference * w.pedal_rate_reference
    return {
        "progress": w.progress * distance / (w.reference_speed / 3.6),
        "time": -w.time * dt,
        "comfort": -w.comfort * dt * comfort * comfort,
        "safety_ltr": -w.ltr * dt * ltr * ltr,
        "safety_sideslip": -w.sideslip * dt * beta * beta,
        "safety_lane": -w.lane * dt * lane * lane,
        "safety_brake": -w.brake * dt * hot * hot,
        "safety_wheel_lock": -w.wheel_lock * dt * locked_fraction,
        "safety_failure": -w.failure if failed else 0.0,
        "smoothness": -w.smoothness * dt * (pedal_rate * pedal_rate
                                            + retarder_rate * retarder_rate) / r2,
    }  # fmt: skip


def total(terms: Mapping[str, float]) -> float:
    """The reward: the sum of the terms, in their order."""
    return float(sum(terms.values()))


__all__ = ["TERMS", "RewardWeights", "reward_terms", "total"]
