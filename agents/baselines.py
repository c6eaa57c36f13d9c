"""The long-descent baselines of the benchmark: speeds that a rule, a model or a table chooses
from what is known at the top of the descent.

* :class:`CruiseJTG` (``cruise_jtg``) - a constant speed for the whole episode: the JTG D20
  design speed of the fastest class whose maximum grade admits the grade of the road's longest
  descent (``info["descent"]``; its grade from the ``descent`` observation when there is one),
  within the ``[jtg]`` speed range;
* :class:`GSRSRule` (``gsrs``) - the FHWA Grade Severity Rating System's weight-specific
  speed (the faithful model, :func:`truckgym.eval.gsrs_table.weight_specific_speeds`: T_f +
  T_e within 500 F from 150 F at the top, whole mph up to 65) for the episode's gross mass
  (``info["vehicle"]["gross_mass"]``) and the longest descent's grade (as ``cruise_jtg``'s) and
  length; the braking curve to it before the descent, constant on it, ``max_speed`` after it;
* :class:`ModelRule` (``model``) - our brake model's safe descent speed
  (:func:`~truckgym.envs.vehicle.descent.safe_descent_speed`) for the episode's vehicle
  config, replanned from the current drum temperature as the truck goes down.

Each drives the env's cruise controller with a speed: in ``target_speed`` mode (the default)
or, with the ``mode=descent`` argument (``gsrs:mode=descent``), in the ``descent`` mode with
the endurance-brake lever off and the automatic gear choice (the same driving).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from truckgym.agents.controller_base import (
    OBS_BRAKE_T,
    OBS_DESCENT_GRADE,
    OBS_DESCENT_LENGTH,
    AssetParams,
    SpeedAction,
    braking_curve,
    check_obs,
    speed_range,
)
from truckgym.envs.params import check_positive, unit


@dataclass(frozen=True)
class ModelParams(AssetParams):
    """Brake-model descent speed (``assets/agents/controllers.toml [model]``)."""

    _table: ClassVar[str] = "model"

    max_speed: float = field(metadata=unit("km/h", "never faster"))
    min_speed: float = field(metadata=unit("km/h", "never slower"))
    deceleration: float = field(metadata=unit("m/s^2", "braking curve to the descent speed"))
    temperature_limit: float = field(metadata=unit("degC", "hottest drum at the bottom"))
    retarder: float = field(metadata=unit("-", "retarder fill of the prediction, 0-1"))
    replan_distance: float = field(metadata=unit("m", "replan every this far"))
    resolution: float = field(metadata=unit("km/h", "speed grid of the search"))

    def __post_init__(self) -> None:
        speed_range(self, "min_speed", "max_speed")
        check_positive(self, "deceleration", "temperature_limit", "replan_distance", "resolution")
        if not 0.0 <= self.retarder <= 1.0:
            raise ValueError(f"ModelParams.retarder must be in [0, 1], got {self.retarder!r}")


@dataclass(frozen=True)
class GSRSParams(AssetParams):
    """GSRS weight-specific speed (``[gsrs]``; the GSRS model's own constants are
    ``assets/eval/gsrs.toml``)."""

    _table: ClassVar[str] = "gsrs"

    max_speed: float = field(metadata=unit("km/h", "never faster"))
    min_speed: float = field(metadata=unit("km/h", "never slower (and no safe speed)"))
    deceleration: float = field(metadata=unit("m/s^2", "braking curve to the descent speed"))

    def __post_init__(self) -> None:
        speed_range(self, "min_speed", "max_speed")
        check_positive(self, "deceleration")


def _descent(info, obs=None) -> tuple[float, float, float] | None:
    """(start [m], end [m], downgrade [-, > 0 downhill]) of the road's longest descent
    (``info["descent"]``), or None. Its grade is the ``descent`` observation's (the mean of
    the tangent grades, what a "steep descent" sign gives) when that observation previews this
    stretch (the same length), else ``info``'s mean grade from start to end (which the vertical
    curves at its ends flatten: 6.8 % for an 8 % descent of 500 m)."""
    d = (info or {}).get("descent")
    if d is None:
        return None
    start, end, downgrade = float(d["start"]), float(d["end"]), -float(d["grade"])
    previews = obs is not None and obs.shape[0] > OBS_DESCENT_LENGTH
    if previews and abs(float(obs[OBS_DESCENT_LENGTH]) - (end - start)) < 1.0:
        downgrade = -float(obs[OBS_DESCENT_GRADE])
    return start, end, downgrade


class GSRSRule(SpeedAction):
    """GSRS's weight-specific speed for the episode's gross mass and the longest descent
    (module notes): the highest whole mph whose T_f + T_e stays within the limit, or
    ``min_speed`` when none does; chosen once per episode, the braking curve to it before the
    descent, the speed on it, ``max_speed`` after it."""

    def __init__(self, *, mode: str = "target_speed", **overrides):
        self.params, self.name = GSRSParams.from_asset(**overrides), "gsrs"
        self._set_mode(mode)
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self.speed: float | None = None  # [km/h] this episode's descent speed

    def act(self, obs, info) -> np.ndarray:
        o = check_obs(obs)
        p = self.params
        d, station = _descent(info, o), (info or {}).get("station")
        if d is None or station is None or d[2] <= 0.0:
            return self.speed_action(p.max_speed)
        start, end, downgrade = d
        if self.speed is None:
            v = self.descent_speed(downgrade, end - start, info)
            self.speed = min(max(v, p.min_speed), p.max_speed)
        if station >= end:
            return self.speed_action(p.max_speed)
        v = self.speed
        if station < start:
            v = min(p.max_speed, braking_curve([v], [start - station], p.deceleration))
        return self.speed_action(v)

    @staticmethod
    def gsrs_speed(downgrade: float, length: float, mass: float) -> float:
        """[km/h] GSRS's speed for ``length`` [m] of ``downgrade`` [-] at ``mass`` [kg] (0 if
        no speed is safe)."""
        from truckgym.eval.gsrs_table import weight_specific_speed

        return weight_specific_speed(min(downgrade, 0.99), length, mass)

    def descent_speed(self, downgrade: float, length: float, info) -> float:
        """[km/h] the speed for ``length`` [m] of ``downgrade`` at the episode's gross mass."""
        vehicle = (info or {}).get("vehicle") or {}
        if "gross_mass" in vehicle:
            mass = float(vehicle["gross_mass"])  # [kg]
        else:
            from truckgym.envs.vehicle.config import default_config

            mass = default_config().gross_mass
        return self.gsrs_speed(downgrade, length, mass)


class CruiseJTG(SpeedAction):
    """A constant speed: JTG D20's design speed for the longest descent's mean grade (the
    ``[jtg]`` table's classes and speed range), ``max_speed`` on a road without a descent."""

    def __init__(self, *, mode: str = "target_speed", **overrides):
        from truckgym.agents.controllers import JTGRule

        self._jtg = JTGRule(**overrides)
        self.params, self.name = self._jtg.params, "cruise_jtg"
        self._set_mode(mode)
        self.reset()

    def reset(self, seed: int | None = None) -> None:
        self.speed: float | None = None  # [km/h] this episode's speed

    def act(self, obs, info) -> np.ndarray:
        o = check_obs(obs)
        if self.speed is None:
            d = _descent(info, o)
            ok = d is not None and d[2] > 0.0
            self.speed = self._jtg.design_speed(d[2], 0.0) if ok else self.params.max_speed
        return self.speed_action(self.speed)


class ModelRule(SpeedAction):
    """The largest constant speed whose predicted hottest-drum temperature at the bottom of the
    road's longest descent (``info["descent"]``: start, end, mean grade) stays at or below the
    limit, from the current drum temperature (observation) and station (``info["station"]``);
    :func:`~truckgym.envs.vehicle.descent.safe_descent_speed` with the driveline's hold-gear
    engine braking and the retarder. Before the descent the target is the braking curve to that
    speed at its start, on it the speed is replanned every ``replan_distance``, after it the
    target is ``max_speed``. Brake temperature only: curves and comfort are not its business.

    The prediction is made for the episode's vehicle: its config comes with the reset's
    ``info["vehicle"]["config"]`` (gross mass, brakes, driveline, endurance brake, road loads);
    without one, the environments' default vehicle."""

    def __init__(self, *, mode: str = "target_speed", **overrides):
        self.params = ModelParams.from_asset(**overrides)
        self.name = "model"
        self._set_mode(mode)
        self._vehicle = self._driveline = None
        self._use_vehicle(None)
        self.reset()

    def _use_vehicle(self, config) -> None:
        from truckgym.envs.vehicle.config import default_config
        from truckgym.envs.vehicle.driveline import Driveline

        config = default_config() if config is None else config
        if config == self._vehicle:
            return
        self._vehicle = config
        # the driveline's long-downgrade gear choice with the wheel asset's rolling radius
        self._driveline = Driveline(
            config.driveline, wheel_radius=config.wheel.radius, endurance=config.endurance
        )
        self._ambient = config.brakes.ambient_temperature  # [C]

    def reset(self, seed: int | None = None) -> None:
        self._plan: tuple[float, float] | None = None  # (station planned at [m], speed [km/h])
        self._descent = None
        self.plans = 0  # safe_descent_speed calls this episode

    def safe_speed(self, downgrade: float, length: float, temperature: float) -> float:
        """[km/h] the safe constant speed for ``length`` [m] of ``downgrade`` from drums at
        ``temperature`` [C]."""
        from truckgym.envs.vehicle.descent import safe_descent_speed

        p = self.params
        if downgrade <= 0.0 or length <= 1.0:
            return p.max_speed
        if temperature >= p.temperature_limit:
            return p.min_speed
        self.plans += 1
        c = self._vehicle
        v = safe_descent_speed(
            min(downgrade, 0.12),
            length,
            c.gross_mass,
            temperature_limit=p.temperature_limit,
            retarder=p.retarder,
            initial_temperature=temperature,
            ambient_temperature=self._ambient,
            brakes=c.brakes,
            driveline=self._driveline,
            road=c.road_loads,
            brake_torques=c.brake_torques,
            speed_range=(p.min_speed / 3.6, p.max_speed / 3.6),
            resolution=p.resolution / 3.6,
        )
        return min(max(v * 3.6, p.min_speed), p.max_speed)

    def act(self, obs, info) -> np.ndarray:
        o = check_obs(obs)
        p = self.params
        vehicle = (info or {}).get("vehicle") or {}
        if "config" in vehicle:  # the reset's info
            self._use_vehicle(vehicle["config"])
        descent, station = (info or {}).get("descent"), (info or {}).get("station")
        if descent is None or station is None:
            return self.speed_action(p.max_speed)
        if descent != self._descent:
            self._descent, self._plan = dict(descent), None
        start, end = float(descent["start"]), float(descent["end"])
        if station >= end:
            return self.speed_action(p.max_speed)
        here = max(float(station), start)
        if self._plan is None or here - self._plan[0] >= p.replan_distance:
            temp = float(np.max(o[OBS_BRAKE_T]))  # [C] hottest drum
            self._plan = (here, self.safe_speed(-float(descent["grade"]), end - here, temp))
        v = self._plan[1]
        if station < start:
            v = min(p.max_speed, braking_curve([v], [start - station], p.deceleration))
        return self.speed_action(v)


__all__ = ["CruiseJTG", "GSRSParams", "GSRSRule", "ModelParams", "ModelRule"]
