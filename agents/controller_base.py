"""What the baseline controllers share: where they read the observation (by feature name), the
observation and speed checks, the base of their parameter sets (a table of
``assets/agents/controllers.toml``), the braking curve to a lower speed ahead, and the action
that asks for a speed in the env's ``target_speed`` or ``descent`` action mode.

:mod:`truckgym.agents.controllers` (the protocol, the specs and the simple baselines) and
:mod:`truckgym.agents.baselines` (the descent baselines) both build on it.
"""

from __future__ import annotations

from typing import ClassVar, Self

import numpy as np

from truckgym.envs.observation import (
    N_FEATURES,
    OBSERVATION_SIZES,
    PREVIEW_DISTANCES,
    brake_names,
    feature_index,
    feature_slice,
    preview_names,
)
from truckgym.envs.params import from_asset
from truckgym.envs.spec import TARGET_SPEED_RANGE, descent_action_of, target_action

#: [m] stations of the grade/curvature preview in the observation (0 = the front axle)
PREVIEW = (0.0, *PREVIEW_DISTANCES)
#: where the controllers read the observation, looked up by feature name (docs/envs.md)
OBS_SPEED = feature_index("speed")
OBS_GRADE_HERE = feature_index("grade")  # at the front axle
OBS_GRADE = feature_slice(preview_names("grade"))
OBS_CURVATURE = feature_slice(preview_names("curvature"))
OBS_BRAKE_T = feature_slice(brake_names())
#: the ``descent`` observation's remaining downhill stretch (tangent grades): grade, length
OBS_DESCENT_GRADE = feature_index("descent_grade")
OBS_DESCENT_LENGTH = feature_index("descent_length")
ASSET = "agents/controllers.toml"
#: the action modes a speed baseline can drive (a speed for the env's cruise controller)
SPEED_MODES = ("target_speed", "descent")


def check_obs(obs) -> np.ndarray:
    """``obs`` as a float64 vector of one of the observation sizes (``ValueError`` otherwise)."""
    a = np.asarray(obs, dtype=np.float64)
    if a.ndim != 1 or a.shape[0] not in OBSERVATION_SIZES.values():
        raise ValueError(
            f"obs must be the {N_FEATURES}-feature observation of docs/envs.md (or the "
            f"{OBSERVATION_SIZES['descent']}-feature 'descent' one), got shape {a.shape}"
        )
    return a


def check_speed(obj, name: str) -> None:
    """``obj.name`` [km/h] inside the target-speed range."""
    v = getattr(obj, name)
    t0, t1 = TARGET_SPEED_RANGE
    if not t0 <= v <= t1:
        raise ValueError(f"{type(obj).__name__}.{name} must be in [{t0:g}, {t1:g}] km/h, got {v!r}")


def speed_range(obj, lo: str, hi: str) -> None:
    """``obj.lo`` <= ``obj.hi``, both [km/h] inside the target-speed range."""
    check_speed(obj, lo)
    check_speed(obj, hi)
    a, b = getattr(obj, lo), getattr(obj, hi)
    if a > b:
        raise ValueError(f"{type(obj).__name__}.{lo} must be <= {hi}, got {a!r} > {b!r}")


class AssetParams:
    """A controller's parameters, read from its table of ``assets/agents/controllers.toml``."""

    _table: ClassVar[str]  # the table of the asset

    @classmethod
    def from_asset(cls, **overrides) -> Self:
        return from_asset(cls, ASSET, cls._table, **overrides)


def braking_curve(limits_kmh, distances, deceleration: float) -> float:
    """The fastest speed now [km/h] from which every limit ``limits_kmh`` at ``distances`` [m]
    ahead is reached by decelerating at ``deceleration`` [m/s^2]: min sqrt(v_i^2 + 2 a d_i)."""
    v = np.asarray(limits_kmh, dtype=float) / 3.6
    d = np.maximum(np.asarray(distances, dtype=float), 0.0)
    return float(np.min(np.sqrt(v * v + 2.0 * deceleration * d)) * 3.6)


class SpeedAction:
    """The action of a speed baseline in its ``action_mode``: ``target_speed`` (Box(1), the
    speed) or ``descent`` (Box(3): the speed, the endurance-brake lever off, so the cruise
    controller blends it on its own, and the automatic gear choice: the same driving as
    ``target_speed``)."""

    action_mode = "target_speed"

    def _set_mode(self, mode: str) -> None:
        if mode not in SPEED_MODES:
            raise ValueError(f"mode must be one of {SPEED_MODES}, got {mode!r}")
        self.action_mode = mode

    def speed_action(self, speed_kmh: float) -> np.ndarray:
        """The action asking for ``speed_kmh`` [km/h] in this controller's action mode."""
        if self.action_mode == "descent":
            return descent_action_of(speed_kmh, 0.0, "auto")
        return target_action(speed_kmh)

    def check_spaces(self, observation_space, action_space) -> None:
        """``ValueError`` if the env's action space is not the one of :attr:`action_mode`."""
        want = (3,) if self.action_mode == "descent" else (1,)
        if tuple(action_space.shape or ()) != want:
            raise ValueError(
                f"controller {getattr(self, 'name', type(self).__name__)!r} acts in "
                f"{self.action_mode!r} mode (shape {want}) but the env's action space is "
                f"{action_space}"
            )


__all__ = [
    "ASSET",
    "OBS_BRAKE_T",
    "OBS_CURVATURE",
    "OBS_DESCENT_GRADE",
    "OBS_DESCENT_LENGTH",
    "OBS_GRADE",
    "OBS_GRADE_HERE",
    "OBS_SPEED",
    "PREVIEW",
    "SPEED_MODES",
    "AssetParams",
    "SpeedAction",
    "braking_curve",
    "check_obs",
    "check_speed",
    "speed_range",
]
