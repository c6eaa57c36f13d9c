"""The policy of ``truckgym learnt-limits``: where its SB3 zip is, its algorithm, its
observation statistics and the env arguments it was trained with (:class:`Policy`, resolved from
the model's ``config.yaml`` by :func:`resolve_policy`; the shipped reference policy without a
model), and the truck it drives (:func:`with_vehicle`, :func:`vehicle_note`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

from truckgym.agents.controllers import LOADABLE_ALGOS, vecnormalize_path
from truckgym.agents.policy import config_path
from truckgym.envs.vehicle.config import DEFAULT_VEHICLE

ALGOS = LOADABLE_ALGOS
#: env arguments taken from a training config.yaml (the rest of the scenario is ours)
ENV_KEYS = (
    "action_mode",
    "control_hz",
    "physics_hz",
    "tire_model",
    "vehicle",
    "payload",
    "vehicle_choices",
    "payload_range",
    "observation",
    "anti_lock",
)


@dataclass(frozen=True)
class Policy:
    """Where a policy is and how to run it (picklable; each worker loads it once)."""

    path: str  # the SB3 zip
    algo: str
    vecnormalize: str | None  # path of vecnormalize.pkl, or None
    env_kwargs: tuple  # ((key, value), ...) from config.yaml (and --vehicle / --payload)
    deterministic: bool = True
    action_repeat: int = 1  # env steps each action is held (config.yaml; the trained policy's)


def _reference_model() -> Path:
    root = files("truckgym.assets") / "agents"
    found = sorted(Path(str(root)).rglob("*.zip")) if root.is_dir() else []
    ref = [p for p in found if "reference" in str(p.relative_to(Path(str(root)))).lower()]
    pick = ref or found
    named = sorted((p for p in pick if p.name == "model.zip"), key=lambda p: len(p.parts))
    if named:  # truckgym train's final model (not its checkpoints or best_model.zip)
        return named[0]
    if len(pick) != 1:
        raise FileNotFoundError(
            "no shipped reference policy found under truckgym.assets/agents "
            f"({len(found)} model zips: {[p.name for p in found]}); pass model=PATH "
            "(--model PATH) and algo (--algo)"
        )
    return pick[0]


def resolve_policy(model: str | None, algo: str | None, deterministic: bool = True) -> Policy:
    """The :class:`Policy` for ``model`` (None: the shipped reference) and ``algo`` (None: from
    the config.yaml beside the model, else ``"ppo"``); errors name the argument."""
    path = _reference_model() if model is None else Path(model)
    if path.is_dir():
        path = path / "model.zip"
    if not path.is_file():
        raise ValueError(
            f"model must be an SB3 model zip (or a directory with model.zip), got "
            f"{str(model)!r}: no such file {str(path)!r}"
        )
    cfg = {}
    # beside the model, or one folder up (truckgym train's checkpoints/model_<n>_steps.zip)
    cfg_path = config_path(path)
    if cfg_path is not None:
        import yaml

        cfg = yaml.safe_load(cfg_path.read_text()) or {}
    name = algo or cfg.get("algo") or "ppo"
    if not isinstance(name, str) or name.lower() not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    env = {k: v for k, v in (cfg.get("env_kwargs") or {}).items() if k in ENV_KEYS}
    vn = vecnormalize_path(path)
    repeat = cfg.get("action_repeat", 1)
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise ValueError(
            f"action_repeat in the config.yaml beside {str(path)!r} must be an "
            f"integer >= 1, got {repeat!r}"
        )
    return Policy(
        str(path),
        name.lower(),
        None if vn is None else str(vn),
        tuple(sorted(env.items())),
        bool(deterministic),
        repeat,
    )


def with_vehicle(
    policy: Policy, vehicle: str | None = None, payload: float | None = None
) -> Policy:
    """``policy`` with the env's vehicle and payload set (None: the policy's own). A given
    vehicle replaces ``vehicle_choices``, a given payload ``payload_range``; the result is
    validated (``ValueError`` naming ``vehicle`` or ``payload``)."""
    from truckgym.eval.runs import vehicle_config

    env = dict(policy.env_kwargs)
    if vehicle is not None:
        env["vehicle"] = vehicle
        env.pop("vehicle_choices", None)
    if payload is not None:
        env["payload"] = vehicle_config(DEFAULT_VEHICLE, payload).payload
        env.pop("payload_range", None)
    vehicle_config(env.get("vehicle", DEFAULT_VEHICLE), env.get("payload"))
    return dataclasses.replace(policy, env_kwargs=tuple(sorted(env.items())))


def vehicle_note(env_kwargs) -> str:
    """The truck of the runs, for the report."""
    from truckgym.eval.runs import vehicle_config, vehicle_text

    env = dict(env_kwargs)
    text = vehicle_text(vehicle_config(env.get("vehicle", DEFAULT_VEHICLE), env.get("payload")))
    draws = []
    if env.get("vehicle_choices") is not None:
        draws.append(f"the vehicle drawn per episode from {list(env['vehicle_choices'])}")
    if env.get("payload_range") is not None:
        draws.append(f"the payload drawn per episode from {list(env['payload_range'])}")
    return text + (f" ({'; '.join(draws)})" if draws else "")


__all__ = [
    "ALGOS",
    "ENV_KEYS",
    "Policy",
    "resolve_policy",
    "vehicle_note",
    "with_vehicle",
]
