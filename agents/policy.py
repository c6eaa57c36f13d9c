"""The SB3 policy adapter: :class:`PolicyController`, an SB3 model as a
:class:`~truckgym.agents.controllers.Controller`, and the one way a policy is loaded
(:meth:`PolicyController.load`: the benchmark's ``ppo`` and ``sb3:`` specs, the learnt limits).

The model's VecNormalize statistics are applied to every observation, frozen as in evaluation;
the action is held for the trained ``action_repeat`` and clipped to the model's space.
"""

from __future__ import annotations

import pickle
import re
from pathlib import Path

import numpy as np

from truckgym.envs.spec import ACTION_MODES

REFERENCE_DIR = "agents/reference/ppo_LongDownhill-v0"  # in truckgym.assets
#: controller name -> its shipped reference directory under ``truckgym.assets``
#: (``truckgym publish-reference`` writes the ``-v1`` ones with each seed under ``seeds/``)
REFERENCES = {
    "ppo": REFERENCE_DIR,
    "ppo_v1": "agents/reference/ppo_LongDownhill-v1",
    "sac_v1": "agents/reference/sac_LongDownhill-v1",
}
#: the controller spec heads whose argument is a model path (``ppo:<model.zip>``,
#: ``sb3:<model.zip>``): the benchmark expands their seeds, the episode log hashes their files
LEARNT = ("ppo", "sb3")


def _zero(_progress: float) -> float:
    return 0.0


#: training-only objects not unpickled for inference (schedules pickled by other packages, such
#: as RL Zoo's linear schedule, would need those packages installed)
_INFERENCE_ONLY = {
    "learning_rate": 0.0,
    "lr_schedule": _zero,
    "clip_range": _zero,
    "clip_range_vf": None,
}


#: the SB3 algorithms a policy zip is loaded for (training supports a subset, agents/config.py)
LOADABLE_ALGOS = ("ppo", "a2c", "sac", "td3", "ddpg")


def load_model(path: Path, algo: str):
    """The SB3 model of the zip ``path`` for ``algo`` (on the CPU, without the training-only
    objects: inference needs none of them)."""
    import stable_baselines3 as sb3

    return getattr(sb3, algo.upper()).load(str(path), device="cpu", custom_objects=_INFERENCE_ONLY)


def vecnormalize_path(path: str | Path) -> Path | None:
    """The VecNormalize statistics that go with the model zip ``path``, or None: for a
    checkpoint ``model_<n>_steps.zip`` the ``vecnormalize_<n>_steps.pkl`` beside it; else
    ``vecnormalize.pkl`` beside it (``truckgym train``) or in the folder named like the zip
    (RL Zoo's ``<env>.zip`` + ``<env>/vecnormalize.pkl``)."""
    path = Path(path)
    m = re.fullmatch(r"model_(\d+)_steps\.zip", path.name)
    if m:
        found = [path.with_name(f"vecnormalize_{m.group(1)}_steps.pkl")]
    else:
        found = [path.with_name("vecnormalize.pkl"), path.with_suffix("") / "vecnormalize.pkl"]
    return next((p for p in found if p.is_file()), None)


def config_path(path: Path) -> Path | None:
    """The ``truckgym train`` record of the model zip ``path``: ``config.yaml`` beside it (the
    final ``model.zip``), else one folder up (``checkpoints/model_<n>_steps.zip``,
    ``eval/best_model.zip``); None if neither exists."""
    for cfg in (path.with_name("config.yaml"), path.parent.parent / "config.yaml"):
        if cfg.is_file():
            return cfg
    return None


def _default_mode(env_id) -> str:
    """The action mode an env id registers by default (``-v1``: :data:`V1_DEFAULTS`)."""
    from truckgym.envs.registration import VERSIONS

    entry = VERSIONS.get(str(env_id).split(":")[-1])
    return entry[2].get("action_mode", "pedal") if entry is not None else "pedal"


def _algo_of(path: Path) -> str:
    """The algorithm of an SB3 zip: its ``config.yaml`` (:func:`config_path`), else the policy
    class."""
    cfg = config_path(path)
    if cfg is not None:
        import yaml

        algo = (yaml.safe_load(cfg.read_text()) or {}).get("algo")
        if algo:
            return str(algo).lower()
    from stable_baselines3.common.save_util import load_from_zip_file

    data, _, _ = load_from_zip_file(
        path, load_data=True, device="cpu", custom_objects=_INFERENCE_ONLY
    )
    module = getattr(data.get("policy_class"), "__module__", "")
    for algo in ("sac", "td3"):
        if f".{algo}." in module:
            return algo
    return "ppo"


def _space(space) -> str:
    return f"{type(space).__name__}(shape={space.shape})"


class PolicyController:
    """An SB3 model as a :class:`Controller`. ``vecnormalize`` is the ``VecNormalize`` (or its
    pickle) the model was trained with: its observation statistics are applied to each
    observation (as in training, never updated). ``action_mode`` defaults to the training
    config's, else to the action space's shape (2: pedal, 1: target_speed)."""

    def __init__(
        self,
        model,
        vecnormalize=None,
        *,
        action_mode: str | None = None,
        action_repeat: int = 1,
        deterministic: bool = True,
        name: str = "sb3",
    ):
        self.model = model
        if isinstance(vecnormalize, (str, Path)):
            # what VecNormalize.load does, without the env it would attach (not needed here)
            with open(vecnormalize, "rb") as fh:
                vecnormalize = pickle.load(fh)
            vecnormalize.training = False  # the statistics are frozen, as in evaluation
            vecnormalize.norm_reward = False
        self.vecnormalize = vecnormalize
        n = int(np.prod(model.action_space.shape))
        # without a record, the action shape: (2,) pedal, (3,) descent, (1,) target_speed
        mode = action_mode or {2: "pedal", 3: "descent"}.get(n, "target_speed")
        if mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}, got {mode!r}")
        self.action_mode = mode
        if (
            isinstance(action_repeat, bool)
            or not isinstance(action_repeat, int)
            or (action_repeat < 1)
        ):
            raise ValueError(f"action_repeat must be an integer >= 1, got {action_repeat!r}")
        self.action_repeat = action_repeat  # env steps each action is held, as in training
        self.deterministic = bool(deterministic)
        self.name = name
        self._held, self._age = None, 0

    @classmethod
    def load(
        cls,
        path: str | Path,
        *,
        algo: str | None = None,
        vecnormalize: str | Path | None = None,
        action_mode: str | None = None,
        action_repeat: int | None = None,
        deterministic: bool = True,
        name: str | None = None,
    ) -> PolicyController:
        """The one way a policy is loaded (the benchmark's ``ppo`` / ``sb3:`` specs, the learnt
        limits): an SB3 model zip for ``algo`` (one of :data:`LOADABLE_ALGOS`; default the
        ``config.yaml`` beside it, else the policy class). Its VecNormalize statistics:
        ``vecnormalize``, else :func:`vecnormalize_path`. ``config.yaml`` beside it or one folder
        up (:func:`config_path`: a checkpoint's or the best evaluation's) gives the action mode
        and the action repeat (``action_mode`` and ``action_repeat`` override
        them). ``ValueError`` naming a missing or unreadable file or an unknown algorithm."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"model file {str(path)!r} does not exist")
        if algo is not None and (not isinstance(algo, str) or algo.lower() not in LOADABLE_ALGOS):
            raise ValueError(f"algo must be one of {LOADABLE_ALGOS}, got {algo!r}")
        if vecnormalize is not None:
            vn = Path(vecnormalize)
            if not vn.is_file():
                raise ValueError(f"vecnormalize file {str(vn)!r} does not exist")
        else:
            vn = vecnormalize_path(path)
        try:
            model = load_model(path, _algo_of(path) if algo is None else algo.lower())
        except Exception as exc:  # any failure to read it is a bad model file
            raise ValueError(
                f"model file {str(path)!r} is not a loadable SB3 model: {exc}"
            ) from exc
        mode, repeat = None, 1
        cfg = config_path(path)
        if cfg is not None:
            import yaml

            doc = yaml.safe_load(cfg.read_text()) or {}
            mode = (doc.get("env_kwargs") or {}).get("action_mode", _default_mode(doc.get("env")))
            repeat = int(doc.get("action_repeat", 1))
        if action_mode is not None:
            mode = action_mode
        if action_repeat is not None:
            repeat = action_repeat
        return cls(
            model,
            vn,
            action_mode=mode,
            action_repeat=repeat,
            deterministic=deterministic,
            name=name or f"sb3:{path}",
        )

    def check_spaces(self, observation_space, action_space) -> None:
        """``ValueError`` naming the model if the env's spaces differ from the model's."""
        mo, ma = self.model.observation_space, self.model.action_space
        if mo.shape != observation_space.shape:
            raise ValueError(
                f"model {self.name!r} was trained on observation space "
                f"{_space(mo)} but the env has observation space "
                f"{_space(observation_space)}"
            )
        if ma.shape != action_space.shape:
            raise ValueError(
                f"model {self.name!r} was trained on action space {_space(ma)} but "
                f"the env has action space {_space(action_space)}"
            )

    def reset(self, seed: int | None = None) -> None:
        self._held, self._age = None, 0

    def act(self, obs, info) -> np.ndarray:
        if self._held is not None and self._age < self.action_repeat:
            self._age += 1
            return self._held.copy()
        o = np.asarray(obs, dtype=np.float32)
        shape = self.model.observation_space.shape
        if o.shape != shape:
            raise ValueError(
                f"model {self.name!r} expects observation space shape {shape}, "
                f"got an observation of shape {o.shape}"
            )
        if self.vecnormalize is not None:
            o = self.vecnormalize.normalize_obs(o).astype(np.float32)
        action, _ = self.model.predict(o, deterministic=self.deterministic)
        lo, hi = self.model.action_space.low, self.model.action_space.high
        self._held = np.clip(np.asarray(action, dtype=np.float32), lo, hi)
        self._age = 1
        return self._held.copy()


def _reference_dir(name: str) -> Path:
    from importlib.resources import files

    if name not in REFERENCES:
        raise ValueError(f"unknown reference policy {name!r}: choose one of {sorted(REFERENCES)}")
    node = files("truckgym.assets")
    for part in REFERENCES[name].split("/"):
        node = node / part
    if not node.is_dir():
        raise ValueError(
            f"the reference policy {name!r} is not installed: no {REFERENCES[name]!r} in "
            "truckgym.assets"
        )
    return Path(str(node))


def reference_model_path(name: str = "ppo") -> Path:
    """The shipped reference policy ``name`` (:data:`REFERENCES`; ``ppo``:
    ``assets/agents/reference/ppo_LongDownhill-v0``): its ``model.zip``."""
    path = _reference_dir(name) / "model.zip"
    if not path.is_file():
        raise ValueError(f"the reference policy {name!r} is not installed: no {str(path)!r}")
    return path


def reference_seed_paths(name: str) -> list[Path]:
    """The ``model.zip`` of every training seed of the shipped reference ``name`` (its
    ``seeds/seed_<k>/``), in seed order; ``ValueError`` if it ships no seeds."""
    found = sorted(
        (_reference_dir(name) / "seeds").glob("seed_*/model.zip"),
        key=lambda p: int(p.parent.name.rsplit("_", 1)[1]),
    )
    if not found:
        raise ValueError(f"the reference policy {name!r} ships no seeds (seeds/seed_<k>/model.zip)")
    return found


__all__ = [
    "LOADABLE_ALGOS",
    "PolicyController",
    "config_path",
    "load_model",
    "reference_model_path",
    "vecnormalize_path",
]
