"""What the environments' action means: the one home of the constants that the env, the
controllers and the evaluator share.

The env decodes an action with these, a controller encodes its intent with them, and the
evaluator validates its sweep arguments against them; importing them from here (instead of
repeating the numbers) keeps the three in step when one changes. Constants that belong to one
part of the package stay there and are imported from it: the observation's preview stations
(:data:`truckgym.envs.observation.PREVIEW_DISTANCES`, they fix the observation's layout) and
the steepest grade a road can have (:data:`truckgym.envs.roads.alignment.MAX_GRADE`).
"""

from __future__ import annotations

import numpy as np

from truckgym.envs.roads.alignment import MAX_GRADE

#: the env's ``action_mode`` values: the pedals themselves, or a speed for the built-in cruise
ACTION_MODES = ("pedal", "target_speed")
#: [km/h] the speeds the ``target_speed`` action -1 and +1 ask for (linear in between)
TARGET_SPEED_RANGE = (10.0, 110.0)
#: [%] the steepest descent a road can have (the roads library's MAX_GRADE in percent)
MAX_SLOPE_PCT = 100.0 * MAX_GRADE


def decode_action(action, shape: tuple[int, ...]) -> tuple[float, float]:
    """The first and last component of an ``action`` of the action space's ``shape``, checked:
    numeric, that shape, finite and in [-1, 1] (``ValueError`` naming ``action`` otherwise)."""
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"action must be numeric, got {action!r}") from exc
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    a0, a1 = float(a[0]), float(a[-1])
    if not (-1.0 <= a0 <= 1.0 and -1.0 <= a1 <= 1.0):  # NaN fails the comparison too
        raise ValueError(f"action must be finite and in [-1, 1], got {a.tolist()}")
    return a0, a1


def pedal_levels(pedal: float, lever: float) -> tuple[float, float, float]:
    """(throttle, service brake, endurance-brake level) in [0, 1] of the ``pedal`` mode's action
    (``pedal`` > 0 throttle, < 0 brake, never both; ``lever`` -1 off to +1 full)."""
    return max(pedal, 0.0), max(-pedal, 0.0), 0.5 * (lever + 1.0)


def target_speed(action: float) -> float:
    """[m/s] the speed the ``target_speed`` action value ``action`` in [-1, 1] asks for."""
    lo, hi = TARGET_SPEED_RANGE
    return (lo + 0.5 * (action + 1.0) * (hi - lo)) / 3.6


def target_action(speed_kmh: float) -> np.ndarray:
    """The ``target_speed`` action (float32, shape (1,)) asking for ``speed_kmh`` [km/h], clipped
    to :data:`TARGET_SPEED_RANGE` (the inverse of :func:`target_speed` up to float32 rounding)."""
    lo, hi = TARGET_SPEED_RANGE
    v = min(max(float(speed_kmh), lo), hi)
    return np.array([2.0 * (v - lo) / (hi - lo) - 1.0], dtype=np.float32)


__all__ = [
    "ACTION_MODES",
    "MAX_SLOPE_PCT",
    "TARGET_SPEED_RANGE",
    "decode_action",
    "pedal_levels",
    "target_action",
    "target_speed",
]
