"""Input checks shared by the libraries: every error names the argument and the allowed range."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

#: Road adhesion factor theta (seed Eqs. 8, 14) lies in (THETA_RANGE[0], THETA_RANGE[1]]; dry
#: asphalt is the reference, 1. Shared by the tire and road libraries.
THETA_RANGE = (0.0, 1.2)


def finite_array(name: str, value, *, nonnegative: bool = False) -> np.ndarray:
    """``value`` as a float64 array; ``ValueError`` naming ``name`` on NaN, inf or negatives."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be numeric, got {value!r}") from exc
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (no NaN or inf), got {arr!r}")
    if nonnegative and np.any(arr < 0.0):
        raise ValueError(f"{name} must be >= 0, got min {arr.min()!r}")
    return arr


def broadcast(named: Mapping[str, np.ndarray]) -> tuple[np.ndarray, ...]:
    """Broadcast the arrays together; on a clash, ``ValueError`` listing every shape."""
    try:
        return tuple(np.broadcast_arrays(*named.values()))
    except ValueError as exc:
        shapes = ", ".join(f"{k} {np.shape(v)}" for k, v in named.items())
        raise ValueError(f"arguments have incompatible shapes: {shapes}") from exc


def scalar_in_range(
    name: str,
    value,
    lo: float = -math.inf,
    hi: float = math.inf,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
) -> float:
    """``value`` as a float inside the interval; the error states the interval in math notation."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a number, got {value!r}") from exc
    below = x <= lo if lo_open else x < lo
    above = x >= hi if hi_open else x > hi
    if not math.isfinite(x) or below or above:
        left = "(" if lo_open or lo == -math.inf else "["
        right = ")" if hi_open or hi == math.inf else "]"
        raise ValueError(f"{name} must be in {left}{lo:g}, {hi:g}{right}, got {value!r}")
    return x


#: [Hz] the physics rates the vehicle accepts (its time-step study covers this range)
PHYSICS_HZ_RANGE = (50.0, 10_000.0)


def rates(control_hz, physics_hz) -> tuple[float, float, int]:
    """(control_hz, physics_hz [Hz], physics sub-steps per control step): the physics rate in
    :data:`PHYSICS_HZ_RANGE`, the control rate in (0, physics_hz] and dividing it."""
    physics_hz = scalar_in_range("physics_hz", physics_hz, *PHYSICS_HZ_RANGE)
    control_hz = scalar_in_range("control_hz", control_hz, 0.0, physics_hz, lo_open=True)
    n_sub = round(physics_hz / control_hz)
    if abs(physics_hz / control_hz - n_sub) > 1e-9 * n_sub:
        raise ValueError(
            f"control_hz must divide physics_hz = {physics_hz:g} Hz, got {control_hz!r}"
        )
    return control_hz, physics_hz, n_sub


def check_segment_pairs(segments, length_name: str, grade, length) -> list[tuple[float, float]]:
    """The ``(grade, length)`` pairs of ``segments``, each value checked by ``grade(value, name)``
    or ``length(value, name)`` (which return it as a float or raise ``ValueError`` naming it):
    the one check of segment lists, for
    :func:`~truckgym.envs.roads.downgrade.gsrs_segments` (``length_m``) and GSRS's
    ``(grade, length_mi)`` segments. The errors name the segment and its field
    (``segments[i] grade``, ``segments[i] <length_name>``)."""
    out = []
    for i, seg in enumerate(segments):
        try:
            g, x = seg
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"segments[{i}] must be a (grade, {length_name}) pair, got {seg!r}"
            ) from exc
        out.append((grade(g, f"segments[{i}] grade"), length(x, f"segments[{i}] {length_name}")))
    return out
