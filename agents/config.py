"""Training configuration: hyperparameter files, command-line overrides, the resolved config.

The hyperparameters of each (algorithm, environment) pair are a YAML file shipped in the package,
``assets/agents/hyperparams/{algo}_{EnvName}.yaml`` (for example ``ppo_LongDownhill-v0.yaml``).
A file has two sections:

* the env id's section (``truckgym/LongDownhill-v0:``) in the RL Baselines3 Zoo format:
  ``n_envs``, ``n_timesteps``, ``policy``, ``normalize``, ``env_kwargs`` (the env's arguments),
  ``env_wrapper`` (only :class:`~truckgym.agents.wrappers.ActionRepeat`, which sets
  ``action_repeat``) and the algorithm's constructor arguments, so the same file is a
  ``python -m rl_zoo3.train --conf-file`` (docs/agents.md);
* ``truckgym:`` what only ``truckgym train`` reads: ``eval_freq``, ``eval_episodes``,
  ``checkpoint_freq`` [agent steps], ``torch_threads``, ``vec_env``, ``action_repeat`` (env
  steps per agent step, if no ``env_wrapper`` sets it).

:func:`resolve_config` merges a file with the command line into a validated
:class:`TrainConfig`, which ``truckgym train`` writes next to the model (``config.yaml``).
"""

from __future__ import annotations

import ast
import copy
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

from truckgym.assets import asset

ALGOS = ("ppo", "sac", "td3")
VEC_ENVS = ("subproc", "dummy")
HYPERPARAMS_DIR = "agents/hyperparams"  # inside truckgym.assets
#: keys of the zoo section that are not constructor arguments of the algorithm
_ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "env_kwargs", "env_wrapper")
#: the one zoo env_wrapper truckgym train understands (-> TrainConfig.action_repeat)
_REPEAT = "truckgym.agents.wrappers.ActionRepeat"


def check_algo(algo: str) -> str:
    """``algo`` lower-cased; ``ValueError`` naming it and the choices if it is not known."""
    if not isinstance(algo, str) or algo.lower() not in ALGOS:
        raise ValueError(f"unknown algo {algo!r}: choose one of {', '.join(ALGOS)}")
    return algo.lower()


def env_name(env_id: str) -> str:
    """``"truckgym:truckgym/LongDownhill-v0"`` -> ``"LongDownhill-v0"``."""
    return env_id.split(":")[-1].split("/")[-1]


def plain_env_id(env_id: str) -> str:
    """The registered id without a ``module:`` prefix."""
    return env_id.split(":", 1)[1] if ":" in env_id else env_id


def worker_env_id(env_id: str) -> str:
    """The ``module:id`` form that processes which never imported truckgym can make
    (SubprocVecEnv workers started by forkserver, docs/envs.md)."""
    if ":" in env_id or not env_id.startswith("truckgym/"):
        return env_id
    return f"truckgym:{env_id}"


def hyperparams_file(algo: str, env_id: str) -> str:
    """The packaged file name for ``algo`` on ``env_id`` (relative to ``truckgym.assets``)."""
    return f"{HYPERPARAMS_DIR}/{check_algo(algo)}_{env_name(env_id)}.yaml"


def parse_value(text: str) -> Any:
    """A command-line value: YAML (numbers, lists, dicts, true/false, null) or the string."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return text
    if isinstance(value, str):  # YAML 1.1 reads "1e-4" (no dot) as a string
        try:
            return float(value)
        except ValueError:
            return value
    return value


def parse_overrides(items, name: str = "overrides") -> dict[str, Any]:
    """``key=value`` items (dotted keys nest: ``policy_kwargs.net_arch=[64,64]``), one YAML/JSON
    mapping string, or a mapping; ``ValueError`` naming ``name`` otherwise."""
    if items is None:
        return {}
    if isinstance(items, Mapping):
        return copy.deepcopy(dict(items))
    if isinstance(items, str):
        items = [items]
    if not isinstance(items, Sequence):
        raise ValueError(f"{name} must be key=value items or a mapping, got {items!r}")
    out: dict[str, Any] = {}
    for item in items:
        if not isinstance(item, str):
            raise ValueError(f"{name} items must be strings, got {item!r}")
        text = item.strip()
        if text.startswith("{"):
            doc = parse_value(text)
            if not isinstance(doc, dict):
                raise ValueError(f"{name}: {item!r} is not a YAML/JSON mapping")
            _merge(out, doc)
            continue
        key, sep, value = text.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"{name}: expected key=value or a YAML/JSON mapping, got {item!r}")
        node = out
        parts = key.strip().split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ValueError(f"{name}: {key!r} nests into a non-mapping value")
        node[parts[-1]] = parse_value(value)
    return out


def _merge(base: dict, extra: Mapping) -> dict:
    """Recursive dict update (``extra`` wins; nested mappings merge)."""
    for k, v in extra.items():
        if isinstance(v, Mapping) and isinstance(base.get(k), dict):
            _merge(base[k], v)
        else:
            base[k] = copy.deepcopy(v)
    return base


def _normalize_kwargs(value) -> dict | None:
    """The zoo's ``normalize`` (bool, dict, or a dict written as a Python literal string)."""
    if value is None or value is False:
        return None
    if value is True:
        return {}
    if isinstance(value, str):
        try:
            value = ast.literal_eval(value)
        except (ValueError, SyntaxError) as exc:
            raise ValueError(f"normalize must be a bool or a mapping, got {value!r}") from exc
    if not isinstance(value, Mapping):
        raise ValueError(f"normalize must be a bool or a mapping, got {value!r}")
    return dict(value)


def _int_field(name: str, value, lo: int, hi: float = math.inf) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value):
        raise ValueError(f"TrainConfig.{name} must be an integer in [{lo}, {hi}], got {value!r}")
    if not lo <= value <= hi:
        raise ValueError(f"TrainConfig.{name} must be an integer in [{lo}, {hi}], got {value!r}")
    return int(value)


@dataclass(frozen=True, kw_only=True)
class TrainConfig:
    """Everything one training run uses (validated; ``config.yaml`` next to the model)."""

    algo: str  # "ppo", "sac" or "td3"
    env: str  # registered id (a "module:" prefix is allowed)
    timesteps: int  # [agent steps] total over all envs (env steps / action_repeat)
    seed: int = 0
    n_envs: int = 1
    policy: str = "MlpPolicy"
    hyperparams: dict = field(default_factory=dict)  # the algorithm's constructor arguments
    env_kwargs: dict = field(default_factory=dict)  # the env's arguments (docs/envs.md)
    normalize: dict | None = None  # VecNormalize arguments; None: no normalisation
    eval_freq: int = 0  # [agent steps] between evaluations, 0: none
    eval_episodes: int = 4
    checkpoint_freq: int = 0  # [agent steps] between checkpoints, 0: none
    vec_env: str = "subproc"  # "subproc" (one process per env) or "dummy" (in process)
    torch_threads: int = 1  # torch CPU threads (the envs want the other cores)
    action_repeat: int = 1  # env steps each agent action is held (ActionRepeat wrapper)
    source: str = ""  # where the hyperparameters came from

    def __post_init__(self) -> None:
        def put(name, value):
            object.__setattr__(self, name, value)

        put("algo", check_algo(self.algo))
        if not isinstance(self.env, str) or not self.env:
            raise ValueError(f"TrainConfig.env must be an env id, got {self.env!r}")
        put("timesteps", _int_field("timesteps", self.timesteps, 1, 1e10))
        put("seed", _int_field("seed", self.seed, 0, 2**31 - 1))
        put("n_envs", _int_field("n_envs", self.n_envs, 1, 64))
        put("eval_freq", _int_field("eval_freq", self.eval_freq, 0))
        put("eval_episodes", _int_field("eval_episodes", self.eval_episodes, 1, 1000))
        put("checkpoint_freq", _int_field("checkpoint_freq", self.checkpoint_freq, 0))
        put("torch_threads", _int_field("torch_threads", self.torch_threads, 1, 256))
        put("action_repeat", _int_field("action_repeat", self.action_repeat, 1, 1000))
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"TrainConfig.vec_env must be one of {VEC_ENVS}, got {self.vec_env!r}")
        if not isinstance(self.policy, str) or not self.policy:
            raise ValueError(f"TrainConfig.policy must be a policy name, got {self.policy!r}")
        for name in ("hyperparams", "env_kwargs"):
            v = getattr(self, name)
            if not isinstance(v, Mapping):
                raise ValueError(f"TrainConfig.{name} must be a mapping, got {v!r}")
            put(name, copy.deepcopy(dict(v)))
        put("normalize", _normalize_kwargs(self.normalize))
        if "seed" in self.hyperparams or "env" in self.hyperparams:
            raise ValueError(
                "TrainConfig.hyperparams must not set 'seed' or 'env' (use --seed and --env)"
            )

    @property
    def action_mode(self) -> str:
        return self.env_kwargs.get("action_mode", "pedal")

    def to_dict(self) -> dict:
        return copy.deepcopy(asdict(self))

    @classmethod
    def from_dict(cls, doc: Mapping) -> TrainConfig:
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(doc) - known)
        if unknown:
            raise ValueError(f"unknown TrainConfig field(s) {unknown}")
        return cls(**doc)

    def save(self, path: str | Path, **extra) -> Path:
        """Write the config (and ``extra`` keys, e.g. versions and timings) as YAML."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        doc = self.to_dict()
        doc.update(extra)
        path.write_text(yaml.safe_dump(doc, sort_keys=False))
        return path

    @classmethod
    def load(cls, path: str | Path) -> TrainConfig:
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"config file {str(path)!r} does not exist")
        doc = yaml.safe_load(path.read_text()) or {}
        return cls.from_dict({k: v for k, v in doc.items() if k in cls.__dataclass_fields__})


def read_hyperparams(algo: str, env_id: str, config: str | Path | None = None) -> tuple[dict, str]:
    """The parsed YAML of ``config`` (a path) or of the packaged file for ``algo`` on
    ``env_id``, and where it came from; ``ValueError`` naming a missing file."""
    if config is not None:
        path = Path(config)
        if not path.is_file():
            raise ValueError(f"config file {str(path)!r} does not exist")
        text, source = path.read_text(), str(path)
    else:
        rel = hyperparams_file(algo, env_id)
        try:
            text = asset(rel).read_text()
        except FileNotFoundError as exc:
            raise ValueError(
                f"no hyperparameter file for {algo} on {plain_env_id(env_id)}: "
                f"{exc}; pass --config PATH"
            ) from exc
        source = f"truckgym.assets/{rel}"
    try:
        doc = yaml.safe_load(text) or {}
    except yaml.YAMLError as exc:
        raise ValueError(f"config file {source!r} is not valid YAML: {exc}") from exc
    if not isinstance(doc, dict):
        raise ValueError(f"config file {source!r} must hold a mapping")
    return doc, source


def resolve_config(
    algo: str = "ppo",
    env: str = "truckgym/LongDownhill-v0",
    *,
    config: str | Path | None = None,
    timesteps: int | None = None,
    seed: int = 0,
    n_envs: int | None = None,
    hyperparams=None,
    env_kwargs=None,
    eval_freq: int | None = None,
    eval_episodes: int | None = None,
    checkpoint_freq: int | None = None,
    vec_env: str | None = None,
    action_repeat: int | None = None,
) -> TrainConfig:
    """The hyperparameter file merged with the command line (``None``: the file's value)."""
    algo = check_algo(algo)
    doc, source = read_hyperparams(algo, env, config)
    key = plain_env_id(env)
    zoo = doc.get(key)
    if zoo is None:
        raise ValueError(f"config file {source!r} has no section {key!r}; found {sorted(doc)}")
    zoo = dict(zoo)
    own = dict(doc.get("truckgym") or {})
    hp = {k: v for k, v in zoo.items() if k not in _ZOO_KEYS}
    _merge(hp, parse_overrides(hyperparams, "hyperparams"))
    ekw = dict(zoo.get("env_kwargs") or {})
    _merge(ekw, parse_overrides(env_kwargs, "env_kwargs"))
    unknown = sorted(
        set(own)
        - {
            "eval_freq",
            "eval_episodes",
            "checkpoint_freq",
            "torch_threads",
            "vec_env",
            "action_repeat",
        }
    )
    if unknown:
        raise ValueError(f"config file {source!r}: unknown truckgym key(s) {unknown}")

    def pick(value, name, default):
        return own.get(name, default) if value is None else value

    repeat = own.get("action_repeat", 1)
    wrappers = zoo.get("env_wrapper") or []
    for w in wrappers if isinstance(wrappers, list) else [wrappers]:
        name, kw = (w, {}) if isinstance(w, str) else next(iter(dict(w).items()))
        if name != _REPEAT:
            raise ValueError(
                f"config file {source!r}: env_wrapper {name!r} is not supported "
                f"by truckgym train (only {_REPEAT})"
            )
        repeat = int((kw or {}).get("repeat", 10))

    return TrainConfig(
        algo=algo,
        env=env,
        timesteps=int(float(zoo.get("n_timesteps", 100_000))) if timesteps is None else timesteps,
        seed=seed,
        n_envs=int(zoo.get("n_envs", 1)) if n_envs is None else n_envs,
        policy=zoo.get("policy", "MlpPolicy"),
        hyperparams=hp,
        env_kwargs=ekw,
        normalize=zoo.get("normalize"),
        eval_freq=pick(eval_freq, "eval_freq", 0),
        eval_episodes=pick(eval_episodes, "eval_episodes", 4),
        checkpoint_freq=pick(checkpoint_freq, "checkpoint_freq", 0),
        vec_env=pick(vec_env, "vec_env", "subproc"),
        torch_threads=own.get("torch_threads", 1),
        action_repeat=repeat if action_repeat is None else action_repeat,
        source=source,
    )


__all__ = [
    "ALGOS",
    "TrainConfig",
    "check_algo",
    "env_name",
    "hyperparams_file",
    "parse_overrides",
    "plain_env_id",
    "read_hyperparams",
    "resolve_config",
    "worker_env_id",
]
