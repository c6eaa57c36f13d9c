"""What the environments' action means: the one home of the constants that the env, the
controllers and the evaluator share.

The env decodes an action with these, a controller encodes its intent with them, and the
evaluator validates its sweep arguments against them; importing them from here (instead of
repeating the numbers) keeps the three in step when one changes. Constants that belong to one
part of the package stay there and are imported from it: the observation's preview stations
(:data:`truckgym.envs.observation.PREVIEW_DISTANCES`, they fix the observation's layout) and
the steepest grade a road can have (:data:`truckgym.envs.roads.alignment.MAX_GRADE`).

The modes: ``pedal`` (throttle or service brake, endurance-brake lever), ``target_speed`` (a
speed for the built-in cruise controller) and ``descent`` (that speed, the endurance-brake lever
as a floor on the controller's level, and a gear request: :func:`descent_action`,
:func:`hold_gear` and :func:`downshift` for what the driveline makes of the request).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from truckgym.envs.roads.alignment import MAX_GRADE

#: the env's ``action_mode`` values: the pedals themselves, a speed for the built-in cruise,
#: or that speed with the endurance-brake lever and a gear request (the long-descent driver)
ACTION_MODES = ("pedal", "target_speed", "descent")
#: the action's shape in each mode (the same for every vehicle)
ACTION_SHAPES = {"pedal": (2,), "target_speed": (1,), "descent": (3,)}
#: [km/h] the speeds the ``target_speed`` action -1 and +1 ask for (linear in between); also
#: the ``descent`` action's a[0]
TARGET_SPEED_RANGE = (10.0, 110.0)
#: the ``descent`` action's gear requests, in the order of their bands of a[2]
GEAR_REQUESTS = ("down", "hold", "auto")
#: [-] the band edges of a[2]: [-1, -1/3) ``"down"``, [-1/3, 1/3) ``"hold"``, [1/3, 1] ``"auto"``
#: (compared in float64 after the float32 action is widened)
GEAR_BAND_EDGES = (-1.0 / 3.0, 1.0 / 3.0)
#: the a[2] value :func:`descent_action_of` writes for each request (the middle of its band;
#: the ends for the outer bands)
GEAR_REQUEST_ACTIONS = {"down": -1.0, "hold": 0.0, "auto": 1.0}
#: [%] the steepest descent a road can have (the roads library's MAX_GRADE in percent)
MAX_SLOPE_PCT = 100.0 * MAX_GRADE


def _array(action, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as a float64 array of ``shape`` (``ValueError`` naming ``action`` otherwise)."""
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"action must be numeric, got {action!r}") from exc
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    return a


def decode_action(action, shape: tuple[int, ...]) -> tuple[float, float]:
    """The first and last component of an ``action`` of the action space's ``shape``, checked:
    numeric, that shape, finite and in [-1, 1] (``ValueError`` naming ``action`` otherwise)."""
    a = _array(action, shape)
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


def gear_request(value: float) -> str:
    """The gear request (one of :data:`GEAR_REQUESTS`) of the ``descent`` action's a[2] =
    ``value`` in [-1, 1] (its band, :data:`GEAR_BAND_EDGES`)."""
    lo, hi = GEAR_BAND_EDGES
    return "down" if value < lo else ("hold" if value < hi else "auto")


def _check_request(request: str) -> None:
    if request not in GEAR_REQUESTS:
        raise ValueError(f"request must be one of {GEAR_REQUESTS}, got {request!r}")


def hold_gear(request: str) -> bool:
    """The driveline's ``hold_gear`` flag (``Controls.hold_gear``) for a gear ``request``.

    ``hold_gear`` is the driveline's engine-brake mode: no upshift below the overspeed limit
    (2500 rpm) and a downshift (skipping gears if needed) whenever the engine falls below
    ``engine_brake_min_speed`` (1600 rpm), into the lowest gear that keeps it at or below
    ``engine_brake_max_speed`` (2100 rpm). ``"hold"`` and ``"down"`` engage it (``"down"`` adds
    :func:`downshift`); ``"auto"`` leaves the shift schedule to itself (which enters the same
    mode while the throttle is 0 and the endurance brake is on)."""
    _check_request(request)
    return request != "auto"


def downshift(request: str) -> bool:
    """The driveline's one-gear-down flag (``Controls.downshift``) for a gear ``request``: true
    for ``"down"`` only.

    A level request: while it is given, the driveline (in its engine-brake mode, as
    :func:`hold_gear`) shifts one gear down whenever no shift is in progress, its
    ``min_shift_interval`` (2 s; 6 s after an upshift) has passed and the lower gear keeps the
    engine at or below the overspeed limit (2500 rpm); otherwise the gear stays. Held, it so
    walks down one gear per interval to the lowest gear the engine can take at that speed: the
    most engine braking."""
    _check_request(request)
    return request == "down"


class DescentAction(NamedTuple):
    """The ``descent`` action decoded."""

    target: float  # [m/s] the cruise controller's target speed (:func:`target_speed`)
    lever: float  # [-] endurance-brake lever level in [0, 1]: the floor of the applied level
    gear: str  # one of GEAR_REQUESTS


def descent_action(action) -> DescentAction:
    """The ``descent`` action ``action`` (shape (3,)) decoded, every component checked:
    numeric, finite and in [-1, 1] (``ValueError`` naming ``action`` otherwise). a[0] the
    target speed (as ``target_speed``), a[1] the endurance-brake lever (-1 off, +1 full: level
    ``(a[1] + 1) / 2``), a[2] the gear request (:func:`gear_request`)."""
    a = _array(action, ACTION_SHAPES["descent"])
    v = a.tolist()
    if not all(-1.0 <= x <= 1.0 for x in v):  # NaN fails the comparison too
        raise ValueError(f"action must be finite and in [-1, 1], got {v}")
    return DescentAction(target_speed(v[0]), 0.5 * (v[1] + 1.0), gear_request(v[2]))


def descent_action_of(speed_kmh: float, lever: float = 0.0, gear: str = "auto") -> np.ndarray:
    """The ``descent`` action (float32, shape (3,)) asking for ``speed_kmh`` [km/h] (clipped to
    :data:`TARGET_SPEED_RANGE`), the endurance-brake ``lever`` level in [0, 1] and the ``gear``
    request (one of :data:`GEAR_REQUESTS`); the inverse of :func:`descent_action` up to float32
    rounding."""
    if gear not in GEAR_REQUESTS:
        raise ValueError(f"gear must be one of {GEAR_REQUESTS}, got {gear!r}")
    if not 0.0 <= lever <= 1.0:
        raise ValueError(f"lever must be in [0, 1], got {lever!r}")
    a0 = float(target_action(speed_kmh)[0])
    return np.array([a0, 2.0 * lever - 1.0, GEAR_REQUEST_ACTIONS[gear]], dtype=np.float32)


def target_action(speed_kmh: float) -> np.ndarray:
    """The ``target_speed`` action (float32, shape (1,)) asking for ``speed_kmh`` [km/h], clipped
    to :data:`TARGET_SPEED_RANGE` (the inverse of :func:`target_speed` up to float32 rounding)."""
    lo, hi = TARGET_SPEED_RANGE
    v = min(max(float(speed_kmh), lo), hi)
    return np.array([2.0 * (v - lo) / (hi - lo) - 1.0], dtype=np.float32)


__all__ = [
    "ACTION_MODES",
    "ACTION_SHAPES",
    "GEAR_BAND_EDGES",
    "GEAR_REQUESTS",
    "GEAR_REQUEST_ACTIONS",
    "MAX_SLOPE_PCT",
    "TARGET_SPEED_RANGE",
    "DescentAction",
    "decode_action",
    "descent_action",
    "descent_action_of",
    "downshift",
    "gear_request",
    "hold_gear",
    "pedal_levels",
    "target_action",
    "target_speed",
]
