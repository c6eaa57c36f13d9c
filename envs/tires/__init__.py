"""Tire models for truckgym (numpy only; no physics engine inside).

- :func:`steady_state_forces` -- closed-form steady state of the distributed LuGre tire
  (seed Eqs. 13-17, M_z from Eq. 12 with the trapezoid of Eq. 16);
- :class:`DistributedLuGre`, :class:`LumpedLuGre` -- dynamic LuGre tires, batched over tires;
- :class:`LuGreFriction` -- the point friction element of seed Eqs. 1-3;
- :class:`MagicFormulaTire`, :func:`mf_forces` -- Pac2002 Magic Formula with combined slip;
- :class:`WheelSet` -- wheel spin and bristle states integrated together, implicitly;
- :func:`make_tire_model` -- build a model by name (``lugre``, ``lugre_lumped``,
  ``magic_formula``, or one added with :func:`register_tire_model`).
"""

from __future__ import annotations

from collections.abc import Callable

from truckgym.envs.tires.lugre import DistributedLuGre, LuGreFriction, LumpedLuGre, TireModel
from truckgym.envs.tires.magic_formula import MagicFormulaTire, mf_forces
from truckgym.envs.tires.params import LuGreParams, MagicFormulaParams, WheelParams
from truckgym.envs.tires.steady import steady_state_forces
from truckgym.envs.tires.wheel import WheelSet, WheelStep

#: name -> ``factory(n_tires, params=None, **kwargs) -> TireModel``, in registration order
#: (:func:`register_tire_model`; the built-in models are registered below like any other)
TIRE_MODEL_FACTORIES: dict[str, Callable[..., TireModel]] = {}
#: a name the vehicle gives Bullet's own contact (``tire_model="bullet"``), not a tire model
_RESERVED = ("bullet",)


def register_tire_model(name: str, factory: Callable[..., TireModel]) -> None:
    """Make ``name`` a tire model: ``make_tire_model(name, n_tires, params, **kwargs)`` returns
    ``factory(n_tires, params, **kwargs)``, a :class:`TireModel` of ``n_tires`` tires (``reset``,
    ``linearize``, ``commit``: the two-stage step :class:`WheelSet` drives), and the vehicle and
    the envs take ``tire_model=name``. ``ValueError`` naming a bad or taken ``name`` or a
    ``factory`` that is not callable."""
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"name must be an identifier such as 'my_tire', got {name!r}")
    if name in TIRE_MODEL_FACTORIES or name in _RESERVED:
        raise ValueError(f"name {name!r} is taken: {(*TIRE_MODEL_FACTORIES, *_RESERVED)}")
    if not callable(factory):
        raise ValueError(
            f"factory must be callable as factory(n_tires, params=None, **kwargs), got {factory!r}"
        )
    TIRE_MODEL_FACTORIES[name] = factory


def tire_model_names() -> tuple[str, ...]:
    """The registered tire models' names, built-ins first."""
    return tuple(TIRE_MODEL_FACTORIES)


def make_tire_model(name: str, n_tires: int, params=None, **kwargs) -> TireModel:
    """A tire model by name; ``params`` defaults to the packaged truck-tire set."""
    factory = TIRE_MODEL_FACTORIES.get(name) if isinstance(name, str) else None
    if factory is None:
        raise ValueError(f"tire model must be one of {tire_model_names()}, got {name!r}")
    model = factory(n_tires, params, **kwargs)
    if not isinstance(model, TireModel) or getattr(model, "n", None) != n_tires:
        raise ValueError(
            f"tire model {name!r}: its factory must return a TireModel of n_tires = "
            f"{n_tires!r} tires, got {model!r}"
        )
    return model


def _lugre(n_tires, params=None, **kwargs):
    return DistributedLuGre(params or LuGreParams.from_asset(), n_tires, **kwargs)


def _lugre_lumped(n_tires, params=None, **kwargs):
    return LumpedLuGre(params or LuGreParams.from_asset(), n_tires, **kwargs)


def _magic_formula(n_tires, params=None, **kwargs):
    return MagicFormulaTire(params or MagicFormulaParams.from_asset(), n_tires, **kwargs)


register_tire_model("lugre", _lugre)
register_tire_model("lugre_lumped", _lugre_lumped)
register_tire_model("magic_formula", _magic_formula)
#: the built-in tire models (:func:`tire_model_names` lists the registered ones)
TIRE_MODELS = tire_model_names()


__all__ = [
    "TIRE_MODELS",
    "TIRE_MODEL_FACTORIES",
    "DistributedLuGre",
    "LuGreFriction",
    "LuGreParams",
    "LumpedLuGre",
    "MagicFormulaParams",
    "MagicFormulaTire",
    "TireModel",
    "WheelParams",
    "WheelSet",
    "WheelStep",
    "make_tire_model",
    "mf_forces",
    "register_tire_model",
    "steady_state_forces",
    "tire_model_names",
]
