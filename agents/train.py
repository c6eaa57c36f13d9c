"""Train a stable-baselines3 agent on a truckgym environment (``truckgym train``).

Hyperparameters come from the YAML file shipped for the algorithm and env
(``assets/agents/hyperparams``, :mod:`truckgym.agents.config`), overridable on the command line
(``--hyperparams learning_rate=1e-4 n_steps=512``, ``--env-kwargs slope=0.08`` or
``--env-kwargs '{slope_range: [0.02, 0.1]}'``); ``--vehicle`` and ``--payload`` set the env's
``vehicle`` and ``payload`` (a given vehicle replaces ``vehicle_choices``, a given payload
``payload_range``). The run writes into ``--out``:

* ``config.yaml`` - the resolved configuration (and, at the end, versions, wall time, steps/s);
* ``model.zip`` and ``vecnormalize.pkl`` - the final model and its observation statistics;
* ``checkpoints/`` - ``model_{n}_steps.zip`` + VecNormalize (+ replay buffer): ``--resume``;
* ``eval/`` - ``evaluations.npz`` and ``best_model.zip`` of the seeded evaluations;
* ``monitor/`` - SB3 Monitor CSVs of the training episodes; ``progress.csv`` and ``tb/``
  (TensorBoard) with the comfort and safety metrics of every episode;
* ``learning_curve.png``.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import logging
import platform
import time
from pathlib import Path

import numpy as np
import yaml

from truckgym.agents.config import (
    ALGOS,
    TrainConfig,
    parse_overrides,
    plain_env_id,
    resolve_config,
    worker_env_id,
)
from truckgym.agents.wrappers import ActionRepeat

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from truckgym.eval.arguments import add_vehicle_arguments  # shared with eval's commands

    parser.add_argument("--algo", default="ppo", help=f"algorithm: {', '.join(ALGOS)}")
    parser.add_argument("--env", default="truckgym/LongDownhill-v0", help="registered env id")
    parser.add_argument(
        "--timesteps",
        type=int,
        default=None,
        help="total agent steps, env steps / action repeat (default: the config's n_timesteps)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the model and the envs")
    parser.add_argument(
        "--seeds",
        type=int,
        nargs="+",
        default=None,
        help="train each of these seeds into OUT/seed_<k>, in parallel through --jobs / "
        "--backend (replaces --seed; agents/train_seeds.py)",
    )
    parser.add_argument("--n-envs", type=int, default=None, help="parallel envs (processes)")
    parser.add_argument("--out", default="out/train", help="output directory")
    parser.add_argument(
        "--config", default=None, help="hyperparameter YAML (default: the packaged one)"
    )
    parser.add_argument(
        "--hyperparams",
        nargs="*",
        default=None,
        metavar="KEY=VALUE",
        help="override algorithm arguments (YAML values)",
    )
    parser.add_argument(
        "--env-kwargs",
        nargs="*",
        default=None,
        metavar="KEY=VALUE",
        help="env arguments (and gymnasium.make's max_episode_steps): key=value items or one "
        "YAML/JSON mapping",
    )
    add_vehicle_arguments(
        parser,
        vehicle_help="vehicle preset or TOML of the envs (default: the config's, else the envs' "
        "default)",
        payload_help="fraction of the rated payload, 0-1.5 (default: the config's, else 1)",
    )
    parser.add_argument("--eval-freq", type=int, default=None, help="agent steps between evals")
    parser.add_argument("--eval-episodes", type=int, default=None, help="episodes per eval")
    parser.add_argument(
        "--checkpoint-freq",
        type=int,
        default=None,
        help="agent steps between checkpoints (0: none)",
    )
    parser.add_argument(
        "--vec-env",
        choices=("subproc", "dummy"),
        default=None,
        help="subproc: a process per env; dummy: all in this one",
    )
    parser.add_argument(
        "--action-repeat",
        type=int,
        default=None,
        help="env steps each action is held (default: the config's)",
    )
    parser.add_argument(
        "--resume", action="store_true", help="continue from the newest checkpoint in --out"
    )
    parser.add_argument(
        "--no-progress", dest="progress", action="store_false", help="no progress bar"
    )
    from truckgym.eval.arguments import add_backend_arguments  # the sweeps' backend

    add_backend_arguments(parser)


def algo_class(algo: str):
    import stable_baselines3 as sb3

    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[algo]


def _schedule(value):
    """The zoo's ``lin_<x>`` learning-rate / clip-range strings -> a linear schedule."""
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])
        return lambda progress_remaining: progress_remaining * start
    return value


def algo_kwargs(cfg: TrainConfig, n_actions: int) -> dict:
    """The algorithm's constructor arguments from the config (zoo conventions resolved)."""
    kw = copy.deepcopy(cfg.hyperparams)
    for key in ("learning_rate", "clip_range", "clip_range_vf"):
        if key in kw:
            kw[key] = _schedule(kw[key])
    if isinstance(kw.get("train_freq"), list):
        kw["train_freq"] = tuple(kw["train_freq"])
    pk = kw.get("policy_kwargs")
    if isinstance(pk, str):
        raise ValueError(f"policy_kwargs must be a YAML mapping, got the string {pk!r}")
    if pk and isinstance(pk.get("activation_fn"), str):
        import torch.nn as nn

        pk["activation_fn"] = getattr(nn, pk["activation_fn"])
    noise = kw.pop("noise_type", None)
    std = float(kw.pop("noise_std", 0.1))
    if noise is not None:
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        cls = {"normal": NormalActionNoise, "ornstein-uhlenbeck": OrnsteinUhlenbeckActionNoise}
        if noise not in cls:
            raise ValueError(f"noise_type must be one of {sorted(cls)}, got {noise!r}")
        kw["action_noise"] = cls[noise](np.zeros(n_actions), std * np.ones(n_actions))
    return kw


def make_env(
    cfg: TrainConfig, n_envs: int, seed: int, monitor_dir: Path | None, vec_env: str | None = None
):
    """The vectorised env (Monitor-wrapped, ``module:id`` so workers find the ids)."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    import truckgym  # noqa: F401 - registers the ids in this process

    kind = cfg.vec_env if vec_env is None else vec_env
    cls = SubprocVecEnv if kind == "subproc" and n_envs > 1 else DummyVecEnv
    return make_vec_env(
        worker_env_id(cfg.env),
        n_envs=n_envs,
        seed=seed,
        # make_vec_env asks for render_mode="rgb_array" unless told: that would load the
        # PyBullet terrain (1 s and 120 MB that PyBullet never frees, per new road)
        env_kwargs={"render_mode": None, **copy.deepcopy(cfg.env_kwargs)},
        vec_env_cls=cls,
        monitor_dir=None if monitor_dir is None else str(monitor_dir),
        monitor_kwargs={"info_keywords": ("termination",)},
        wrapper_class=ActionRepeat if cfg.action_repeat > 1 else None,
        wrapper_kwargs={"repeat": cfg.action_repeat} if cfg.action_repeat > 1 else None,
    )


def _with_vehicle(env_kwargs, vehicle: str | None, payload: float | None):
    """The ``--env-kwargs`` overrides with ``vehicle`` and ``payload`` merged in (None: not
    given); both are checked here, before anything is built (``ValueError`` naming them)."""
    if vehicle is None and payload is None:
        return env_kwargs
    from truckgym.envs.vehicle.config import DEFAULT_VEHICLE, VehicleConfig

    cfg = VehicleConfig.coerce(DEFAULT_VEHICLE if vehicle is None else vehicle, payload)
    out = parse_overrides(env_kwargs, "env_kwargs")
    if vehicle is not None:
        out["vehicle"] = vehicle
    if payload is not None:
        out["payload"] = cfg.payload
    return out


def _check_env(cfg: TrainConfig) -> None:
    """Fail early (in this process, with the env's own message) on a bad id or argument."""
    import gymnasium as gym

    import truckgym  # noqa: F401

    env = gym.make(plain_env_id(cfg.env), **copy.deepcopy(cfg.env_kwargs))
    env.close()


def _versions() -> dict:
    import gymnasium
    import stable_baselines3
    import torch

    import truckgym

    return {
        "truckgym": str(truckgym.__version__),
        "stable_baselines3": str(stable_baselines3.__version__),
        "gymnasium": str(gymnasium.__version__),
        "torch": str(torch.__version__),
        "python": platform.python_version(),
    }


def _logger(out: Path):
    from stable_baselines3.common.logger import configure

    formats = ["csv"]
    try:
        import tensorboard  # noqa: F401

        formats.append("tensorboard")
    except ImportError:  # pragma: no cover - tensorboard is a dependency
        log.warning("tensorboard is not installed: logging to progress.csv only")
    return configure(str(out), formats)


def _registered_kwargs(env_id: str) -> dict:
    """The defaults the env id registers (``gymnasium.spec(id).kwargs``: the ``-v1`` action,
    observation, vehicle and reward weights), recorded in ``config.yaml`` beside the file's
    ``env_kwargs``, so that a run says what it trained on and a resume refuses changed ones."""
    import gymnasium as gym

    import truckgym  # noqa: F401 - registers the ids

    return _plain(dict(gym.spec(env_id).kwargs))


def run(
    algo: str = "ppo",
    env: str = "truckgym/LongDownhill-v0",
    *,
    out: str = "out/train",
    resume: bool = False,
    progress: bool = True,
    vehicle: str | None = None,
    payload: float | None = None,
    seeds=None,
    jobs: int | None = None,
    backend: str = "local",
    address: str | None = None,
    **options,
) -> dict:
    """Train and save; returns a summary dict (paths, timesteps, wall time, steps/s, the last
    evaluation). ``options`` are the keywords of :func:`~truckgym.agents.config.resolve_config`
    (``config``, ``timesteps``, ``seed``, ``n_envs``, ``hyperparams``, ``env_kwargs``,
    ``eval_freq``, ``eval_episodes``, ``checkpoint_freq``, ``vec_env``, ``action_repeat``; None or
    not given: the hyperparameter file's value).

    ``seeds`` (a list) trains each seed into ``out/seed_<k>`` instead, through the backend
    (``jobs``, ``backend``, ``address``): :func:`truckgym.agents.train_seeds.run_seeds`, whose
    result (the per-seed table) is returned."""
    if seeds is not None:
        from truckgym.agents.train_seeds import run_seeds

        options.pop("seed", None)  # --seed's default; the seeds replace it
        return run_seeds(
            seeds,
            out=out,
            resume=resume,
            jobs=jobs,
            backend=backend,
            address=address,
            algo=algo,
            env=env,
            progress=progress,
            vehicle=vehicle,
            payload=payload,
            **options,
        )
    if jobs is not None or backend != "local" or address is not None:
        raise ValueError(
            "jobs, backend and address go with seeds (several training runs), got "
            f"jobs={jobs!r}, backend={backend!r}, address={address!r} without seeds"
        )
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import VecNormalize

    from truckgym.agents.callbacks import (
        Checkpoint,
        EpisodeMetrics,
        ProgressBar,
        SeededEval,
        latest_checkpoint,
        mean_metrics,
    )
    from truckgym.agents.plots import plot_learning_curve

    out_dir = Path(out)
    options["env_kwargs"] = _with_vehicle(options.get("env_kwargs"), vehicle, payload)
    cfg = resolve_config(algo, env, **options)
    if vehicle is not None or payload is not None:  # the flags replace the file's draws
        ekw = dict(cfg.env_kwargs)
        if vehicle is not None:
            ekw.pop("vehicle_choices", None)
        if payload is not None:
            ekw.pop("payload_range", None)
        cfg = dataclasses.replace(cfg, env_kwargs=ekw)
    start = None
    if resume:
        start = latest_checkpoint(out_dir / "checkpoints")
        if start is None:
            raise ValueError(f"resume: no checkpoint in {str(out_dir / 'checkpoints')!r}")
        old = out_dir / "config.yaml"
        if old.is_file():
            prev = TrainConfig.load(old)
            for name in ("algo", "env", "env_kwargs", "normalize", "policy", "action_repeat"):
                if getattr(prev, name) != getattr(cfg, name):
                    raise ValueError(
                        f"resume: {name} {getattr(cfg, name)!r} differs from the "
                        f"checkpoint's {getattr(prev, name)!r} ({old})"
                    )
            before = (yaml.safe_load(old.read_text()) or {}).get("registered_kwargs")
            if before is not None and before != _registered_kwargs(cfg.env):
                raise ValueError(
                    f"resume: the env id {cfg.env!r} now registers the defaults "
                    f"{_registered_kwargs(cfg.env)!r}, the checkpoint was trained with {before!r}"
                    f" ({old})"
                )
    _check_env(cfg)
    torch.set_num_threads(cfg.torch_threads)
    out_dir.mkdir(parents=True, exist_ok=True)
    if start is not None:  # keep the logs of the earlier part (SB3 would overwrite them)
        for name in ("monitor", "progress.csv", "eval/evaluations.npz"):
            old = out_dir / name
            if old.exists():
                stem, dot, ext = name.partition(".")
                old.rename(out_dir / f"{stem}_until_{start[2]}{dot}{ext}")  # eval/evaluations_..
    cfg.save(
        out_dir / "config.yaml", versions=_versions(), registered_kwargs=_registered_kwargs(cfg.env)
    )
    venv = make_env(cfg, cfg.n_envs, cfg.seed, out_dir / "monitor")
    eval_env = None
    logger = None
    try:
        norm = None
        if cfg.normalize is not None:
            nkw = dict(cfg.normalize)
            if "gamma" in cfg.hyperparams:
                nkw.setdefault("gamma", cfg.hyperparams["gamma"])
            if start is not None and start[1] is not None:
                venv = norm = VecNormalize.load(str(start[1]), venv)
                norm.training = True
            else:
                venv = norm = VecNormalize(venv, **nkw)
        cls = algo_class(cfg.algo)
        n_actions = int(np.prod(venv.action_space.shape))
        if start is None:
            model = cls(
                cfg.policy,
                venv,
                seed=cfg.seed,
                verbose=0,
                device="cpu",
                **algo_kwargs(cfg, n_actions),
            )
            done0 = 0
        else:
            model = cls.load(str(start[0]), env=venv, device="cpu")
            buf = start[0].parent / "replay_buffer.pkl"
            if hasattr(model, "replay_buffer") and buf.is_file():
                model.load_replay_buffer(str(buf))
            done0 = model.num_timesteps
            log.info("resuming from %s at %d steps", start[0], done0)
        logger = _logger(out_dir)
        model.set_logger(logger)
        callbacks = [EpisodeMetrics()]
        if cfg.checkpoint_freq > 0:
            callbacks.append(Checkpoint(cfg.checkpoint_freq, out_dir / "checkpoints"))
        ev = None
        if cfg.eval_freq > 0:
            eval_env = make_env(cfg, 1, cfg.seed + 10_000, None, vec_env="dummy")
            if norm is not None:
                eval_env = VecNormalize(
                    eval_env,
                    training=False,
                    norm_reward=False,
                    **{
                        k: v
                        for k, v in cfg.normalize.items()
                        if k not in ("norm_reward", "training")
                    },
                )
            ev = SeededEval(
                eval_env,
                eval_seed=cfg.seed + 10_000,
                n_eval_episodes=cfg.eval_episodes,
                eval_freq=max(1, cfg.eval_freq // cfg.n_envs),
                log_path=str(out_dir / "eval"),
                best_model_save_path=str(out_dir / "eval"),
                deterministic=True,
                verbose=0,
            )
            if start is not None:  # eval/best_model.zip stays the best of every part
                from truckgym.agents.train_seeds import best_eval_return

                best = best_eval_return(out_dir)  # the earlier parts': this one's is renamed
                ev.best_mean_reward = best if np.isfinite(best) else -np.inf
            callbacks.append(ev)
        if progress:
            callbacks.append(ProgressBar(cfg.timesteps, done0))
        remaining = cfg.timesteps - done0
        t0 = time.perf_counter()
        if remaining > 0:
            model.learn(
                remaining,
                callback=CallbackList(callbacks),
                reset_num_timesteps=start is None,
                progress_bar=False,
            )
        wall = time.perf_counter() - t0
        steps = model.num_timesteps - done0
        model_path = out_dir / "model.zip"
        model.save(model_path)
        if norm is not None:
            norm.save(str(out_dir / "vecnormalize.pkl"))
    finally:
        venv.close()
        if eval_env is not None:
            eval_env.close()
        if logger is not None:  # progress.csv and the TensorBoard writer: flushed and closed
            logger.close()
    summary = {
        "model": str(model_path),
        "vecnormalize": str(out_dir / "vecnormalize.pkl") if norm is not None else None,
        "timesteps": int(model.num_timesteps),
        "env_steps": int(model.num_timesteps) * cfg.action_repeat,
        "wall_time_s": wall,
        "steps_per_s": steps / wall if wall > 0 else float("nan"),
        "env_steps_per_s": steps * cfg.action_repeat / wall if wall > 0 else float("nan"),
        "episodes": callbacks[0].episodes,
    }
    if ev is not None and ev.evaluations_results:
        summary["last_eval_mean_return"] = float(np.mean(ev.evaluations_results[-1]))
        summary["last_eval_metrics"] = mean_metrics(ev.eval_metrics)
    cfg.save(
        out_dir / "config.yaml",
        versions=_versions(),
        registered_kwargs=_registered_kwargs(cfg.env),
        result=_plain(summary),
    )
    try:
        summary["learning_curve"] = str(plot_learning_curve(out_dir, repeat=cfg.action_repeat))
    except ValueError as exc:  # too few episodes to plot
        log.info("no learning curve: %s", exc)
    log.info(
        "%s on %s: %d agent steps (%d env steps) in %.0f s (%.0f env steps/s) -> %s",
        cfg.algo,
        cfg.env,
        steps,
        steps * cfg.action_repeat,
        wall,
        summary["env_steps_per_s"],
        model_path,
    )
    return summary


def _plain(d: dict) -> dict:
    """YAML-safe copy (floats, ints, strings, None, nested dicts)."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out[k] = _plain(v)
        elif isinstance(v, (np.floating, float)):
            out[k] = float(v)
        elif isinstance(v, (np.integer, int)):
            out[k] = int(v)
        else:
            out[k] = v
    return out


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
