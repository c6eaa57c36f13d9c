"""Controllers: the :class:`Controller` protocol, the baselines and the SB3 policy adapter.

A controller drives one episode at a time: ``reset(seed)`` at the start of an episode,
``act(obs, info) -> action`` on every control step (``info`` is the one the env returned with
``obs``: the reset's info first), and it declares the ``action_mode`` of the env it needs
(one of ``ACTION_MODES``, docs/envs.md). The baselines read the standard features, which lead
every observation set, so they drive the ``-v1`` ids' ``"descent"`` observation too:

* :class:`Cruise` (``cruise:60``) - constant speed. In ``target_speed`` mode the env's own cruise
  controller (:class:`~truckgym.envs.vehicle.driver.SpeedController`: PI with gravity
  feed-forward, retarder before the service brake) tracks the target, so a constant-speed
  cruise *is* a constant action: that is the choice made here;
* :class:`CruiseLow` (``cruise_low:60``) - the same constant speed in ``descent`` mode with the
  gear request "down" held: the lowest gear the engine's overspeed limit admits, the most
  engine braking at that speed (the slope table's ``--gear low``);
* :class:`PedalCruise` (``cruise_pedal:60``) - the same PI run by the controller itself in
  ``pedal`` mode (throttle, brake and retarder levels), at the control rate;
* :class:`JTGRule` (``jtg``) - the JTG D20 design speed of the grade (maximum-grade table) and
  of the curve radius (minimum radius) at every preview point, reached on a comfortable braking
  curve;
* :class:`~truckgym.agents.baselines.CruiseJTG` (``cruise_jtg``) - a constant speed: the JTG
  D20 design speed for the grade of the road's longest descent;
* :class:`~truckgym.agents.baselines.GSRSRule` (``gsrs``) - GSRS's weight-specific speed (the
  faithful FHWA model) for the episode's gross mass and the longest descent;
* :class:`~truckgym.agents.baselines.ModelRule` (``model``) - our brake model's safe descent
  speed (:func:`~truckgym.envs.vehicle.descent.safe_descent_speed`) for the episode's vehicle,
  replanned with the current drum temperature as the truck goes down
  (:mod:`truckgym.agents.baselines`, re-exported here);
* :class:`~truckgym.agents.policy.PolicyController` (``ppo`` = the shipped reference policy,
  ``sb3:<model.zip>``) - an SB3 model, with the VecNormalize statistics it was trained with
  applied to the observation (:mod:`truckgym.agents.policy`, re-exported here).

:func:`make_controller` builds one from a spec string; any other controller plugs in by name,
registered with :func:`register_controller`, or by import path, ``package.module:Class`` or
``package.module:factory``, with arguments after further colons (``mypkg.ctl:MyCtl:50:gain=0.2``;
values are YAML).
"""

from __future__ import annotations

import contextlib
import importlib
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import ClassVar, Protocol, runtime_checkable

import numpy as np

from truckgym.agents.baselines import CruiseJTG, GSRSParams, GSRSRule, ModelParams, ModelRule
from truckgym.agents.controller_base import ASSET as ASSET  # re-exported
from truckgym.agents.controller_base import OBS_BRAKE_T as OBS_BRAKE_T  # re-exported
from truckgym.agents.controller_base import (
    OBS_CURVATURE,
    OBS_GRADE,
    OBS_GRADE_HERE,
    OBS_SPEED,
    PREVIEW,
    braking_curve,
)
from truckgym.agents.controller_base import AssetParams as _AssetParams
from truckgym.agents.controller_base import check_obs as _check_obs
from truckgym.agents.controller_base import check_speed as _check_speed
from truckgym.agents.controller_base import speed_range as _speed_range
from truckgym.agents.policy import (
    LOADABLE_ALGOS,
    REFERENCE_DIR,
    PolicyController,
    load_model,
    reference_model_path,
    vecnormalize_path,
)
from truckgym.envs.params import check_positive, unit
from truckgym.envs.spec import ACTION_MODES, descent_action_of, target_action


@runtime_checkable
class Controller(Protocol):
    """What the benchmark drives with: an episode-wise policy for one ``action_mode``."""

    action_mode: str  # one of ACTION_MODES: the env mode the actions are for

    def reset(self, seed: int | None = None) -> None:
        """Start of an episode (``seed``: the episode's seed, for stochastic controllers)."""

    def act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        """The action for ``obs`` (float32, inside the env's action space)."""


# ------------------------------------------------------------------------------ parameters
@dataclass(frozen=True)
class CruiseParams(_AssetParams):
    """Constant-speed cruise (``assets/agents/controllers.toml [cruise]``)."""

    _table: ClassVar[str] = "cruise"

    speed: float = field(metadata=unit("km/h", "target speed"))
    control_dt: float = field(metadata=unit("s", "control step of the pedal-mode PI"))

    def __post_init__(self) -> None:
        _check_speed(self, "speed")
        check_positive(self, "control_dt")


@dataclass(frozen=True)
class JTGParams(_AssetParams):
    """JTG design-speed rule (``[jtg]``)."""

    _table: ClassVar[str] = "jtg"

    max_speed: float = field(metadata=unit("km/h", "never faster (the roads' design speed)"))
    min_speed: float = field(metadata=unit("km/h", "beyond the slowest class"))
    deceleration: float = field(metadata=unit("m/s^2", "braking curve to a limit ahead"))
    general_radius: bool = field(metadata=unit("-", "general (True) or limit minimum radius"))

    def __post_init__(self) -> None:
        _speed_range(self, "min_speed", "max_speed")
        check_positive(self, "deceleration")
        if not isinstance(self.general_radius, bool):
            raise ValueError(
                f"JTGParams.general_radius must be true or false, got {self.general_radius!r}"
            )


# ------------------------------------------------------------------------------ baselines
class Cruise:
    """Constant speed [km/h] in ``target_speed`` mode: the env's PI cruise controller
    (retarder before the service brake, gravity feed-forward) tracks the constant action."""

    action_mode = "target_speed"

    def __init__(self, speed: float | None = None):
        kw = {} if speed is None else {"speed": float(speed)}
        self.params = CruiseParams.from_asset(**kw)
        self._action = target_action(self.params.speed)
        self.name = f"cruise:{self.params.speed:g}"

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs, info) -> np.ndarray:
        _check_obs(obs)
        return self._action.copy()


class CruiseLow(Cruise):
    """Constant speed [km/h] in ``descent`` mode in the lowest gear: :class:`Cruise`'s target
    with the endurance-brake lever's floor off (the cruise controller blends it as in
    ``target_speed`` mode) and the gear request ``"down"`` held, so the driveline walks down one
    gear per shift interval to the lowest gear the overspeed limit admits (2500 rpm): the most
    engine braking a driver who downshifts before the grade gets at that speed."""

    action_mode = "descent"

    def __init__(self, speed: float | None = None):
        super().__init__(speed)
        self._action = descent_action_of(self.params.speed, 0.0, "down")
        self.name = f"cruise_low:{self.params.speed:g}"


class PedalCruise:
    """Constant speed [km/h] in ``pedal`` mode: :class:`SpeedController` (the same PI with
    gravity feed-forward and retarder-first blending) run here at the control rate on the
    observed speed and grade, its levels mapped to the pedal actions. Its design model is the
    episode's vehicle's (the reset's ``info["vehicle"]["config"]``; else the default vehicle)."""

    action_mode = "pedal"

    def __init__(self, speed: float | None = None):
        from truckgym.envs.vehicle.driver import SpeedController

        kw = {} if speed is None else {"speed": float(speed)}
        self.params = CruiseParams.from_asset(**kw)
        self._pi = SpeedController()
        self.name = f"cruise_pedal:{self.params.speed:g}"

    def reset(self, seed: int | None = None) -> None:
        self._pi.reset()

    def act(self, obs, info) -> np.ndarray:
        from truckgym.envs.vehicle.driver import SpeedController

        vehicle = (info or {}).get("vehicle") or {}
        if "config" in vehicle and vehicle["config"].driver != self._pi.params:
            self._pi = SpeedController(vehicle["config"].driver)  # a new episode's vehicle
        o = _check_obs(obs)
        c = self._pi.control(
            self.params.speed / 3.6,
            float(o[OBS_SPEED]),
            self.params.control_dt,
            grade=float(o[OBS_GRADE_HERE]),
        )
        pedal = min(max(c.throttle - c.brake, -1.0), 1.0)
        retarder = min(max(2.0 * c.retarder - 1.0, -1.0), 1.0)
        return np.array([pedal, retarder], dtype=np.float32)


class JTGRule:
    """Cruise at the JTG D20 design speed the road allows: at each preview point the fastest
    design-speed class whose maximum grade admits abs(grade) and whose minimum radius (general or
    limit value) admits the curve radius, capped by ``max_speed``; the target is the braking
    curve through those limits (so the truck is at a curve's or a grade's speed when it gets
    there)."""

    action_mode = "target_speed"

    def __init__(self, **overrides):
        from truckgym.assets import load_toml

        self.params = JTGParams.from_asset(**overrides)
        doc = load_toml("roads/jtg_d20.toml")
        order = np.argsort(doc["design_speed"]["value"])[::-1]  # fastest class first
        self._speeds = np.array(doc["design_speed"]["value"], dtype=float)[order]  # [km/h]
        self._grades = np.array(doc["max_grade"]["value"], dtype=float)[order]  # [-]
        key = "min_radius_general" if self.params.general_radius else "min_radius_limit"
        self._radii = np.array(doc[key]["value"], dtype=float)[order]  # [m]
        self.name = "jtg"

    def design_speed(self, grade: float, curvature: float) -> float:
        """[km/h] fastest class allowing ``grade`` [-] and ``curvature`` [1/m], within
        [min_speed, max_speed]."""
        p = self.params
        radius = math.inf if curvature == 0.0 else 1.0 / abs(curvature)
        ok = (self._grades >= abs(grade) - 1e-9) & (self._radii <= radius)
        v = float(self._speeds[np.argmax(ok)]) if ok.any() else p.min_speed
        return min(max(v, p.min_speed), p.max_speed)

    def reset(self, seed: int | None = None) -> None:
        pass

    def act(self, obs, info) -> np.ndarray:
        o = _check_obs(obs)
        limits = [
            self.design_speed(g, k) for g, k in zip(o[OBS_GRADE], o[OBS_CURVATURE], strict=True)
        ]
        return target_action(braking_curve(limits, PREVIEW, self.params.deceleration))


# ------------------------------------------------------------------------------ specs
def _args(parts: list[str]) -> tuple[list, dict]:
    from truckgym.agents.config import parse_value

    args, kwargs = [], {}
    for part in parts:
        key, sep, value = part.partition("=")
        if sep and key.isidentifier():
            kwargs[key] = parse_value(value)
        else:
            args.append(parse_value(part))
    return args, kwargs


def _ppo(*args, **kwargs):
    if args:
        return PolicyController.load(str(args[0]), name=f"ppo:{args[0]}", **kwargs)
    return PolicyController.load(reference_model_path(), name="ppo", **kwargs)


def _reference(name: str) -> Callable[..., Controller]:
    def factory(*args, **kwargs):
        if args:
            raise ValueError(
                f"controller {name!r} takes no path (the shipped reference); "
                f"'{name}:seeds' in the benchmark runs every seed, sb3:<model.zip> another model"
            )
        return PolicyController.load(reference_model_path(name), name=name, **kwargs)

    return factory


def _sb3(*args, **kwargs):
    if not args:
        raise ValueError("controller 'sb3' needs a model path: sb3:<model.zip>")
    return PolicyController.load(str(args[0]), name=f"sb3:{args[0]}", **kwargs)


#: spec name -> factory(*args, **kwargs), in registration order (the registry of
#: :func:`register_controller`; the built-in controllers are registered below like any other)
CONTROLLERS: dict[str, Callable[..., Controller]] = {}


def register_controller(name: str, factory: Callable[..., Controller]) -> None:
    """Make ``name`` a controller spec: :func:`make_controller` (and so the benchmark's
    ``--controllers``) builds ``name:arg:key=value`` as ``factory(arg, key=value)``, which must
    return a :class:`Controller`. ``ValueError`` naming a bad or taken ``name`` or a ``factory``
    that is not callable."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"name must be an identifier such as 'my_controller', got {name!r}")
    if name in CONTROLLERS:
        raise ValueError(f"name {name!r} is taken: the controllers are {tuple(CONTROLLERS)}")
    if not callable(factory):
        raise ValueError(f"factory must be callable as factory(*args, **kwargs), got {factory!r}")
    CONTROLLERS[name] = factory


for _name, _factory in (
    ("cruise", Cruise),
    ("cruise_low", CruiseLow),
    ("cruise_pedal", PedalCruise),
    ("jtg", JTGRule),
    ("gsrs", GSRSRule),
    ("cruise_jtg", CruiseJTG),
    ("model", ModelRule),
    ("ppo", _ppo),
    ("ppo_v1", _reference("ppo_v1")),
    ("sac_v1", _reference("sac_v1")),
    ("sb3", _sb3),
):
    register_controller(_name, _factory)
del _name, _factory
SPEC_HELP = (
    "cruise[:km/h], cruise_low[:km/h], cruise_pedal[:km/h], jtg, cruise_jtg, gsrs, model, ppo "
    "(the -v0 reference policy), ppo_v1 and sac_v1 (the LongDownhill-v1 references; ':seeds' "
    "for all their seeds), ppo:<model.zip>, sb3:<model.zip>, or an import path module:attr[:args]"
)


def make_controller(spec: str) -> Controller:
    """A controller from its spec (``cruise:60``, ``jtg``, ``gsrs``, ``ppo``, ``sb3:run/model.zip``,
    ``package.module:Class:arg:key=value``); ``ValueError`` naming an unknown one."""
    if not isinstance(spec, str) or not spec.strip():
        raise ValueError(f"unknown controller {spec!r}: choose one of {SPEC_HELP}")
    parts = spec.strip().split(":")
    head = parts[0]
    if head in CONTROLLERS:
        factory, rest = CONTROLLERS[head], parts[1:]
    elif len(parts) >= 2 and all(p.isidentifier() for p in head.split(".")):
        try:
            module = importlib.import_module(head)
        except ImportError as exc:
            raise ValueError(
                f"unknown controller {spec!r}: cannot import {head!r} ({exc})"
            ) from exc
        factory = getattr(module, parts[1], None)
        if factory is None or not callable(factory):
            raise ValueError(f"unknown controller {spec!r}: {head!r} has no callable {parts[1]!r}")
        rest = parts[2:]
    else:
        raise ValueError(f"unknown controller {spec!r}: choose one of {SPEC_HELP}")
    args, kwargs = _args(rest)
    try:
        ctrl = factory(*args, **kwargs)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"controller {spec!r}: {exc}") from exc
    if not isinstance(ctrl, Controller) or getattr(ctrl, "action_mode", None) not in ACTION_MODES:
        raise ValueError(
            f"controller {spec!r} does not satisfy the Controller protocol "
            f"(reset, act, action_mode in {ACTION_MODES})"
        )
    if not hasattr(ctrl, "name"):
        with contextlib.suppress(AttributeError):
            ctrl.name = spec
    return ctrl


__all__ = [
    "CONTROLLERS",
    "LOADABLE_ALGOS",
    "REFERENCE_DIR",
    "Controller",
    "Cruise",
    "CruiseJTG",
    "CruiseLow",
    "CruiseParams",
    "GSRSParams",
    "GSRSRule",
    "JTGParams",
    "JTGRule",
    "ModelParams",
    "ModelRule",
    "PedalCruise",
    "PolicyController",
    "braking_curve",
    "load_model",
    "make_controller",
    "reference_model_path",
    "register_controller",
    "target_action",
    "vecnormalize_path",
]
