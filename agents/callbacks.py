"""SB3 callbacks of ``truckgym train``: progress bar, episode metrics, checkpoints, evaluation.

* :class:`ProgressBar` - a tqdm bar over the timesteps (tqdm only; SB3's own bar needs rich);
* :class:`EpisodeMetrics` - at every episode end, the comfort and safety metrics the env puts in
  ``info["metrics"]`` (seat a_v and a_w, max LTR, max sideslip, max brake temperature, speeds),
  the end reason (completion, failure and truncation rates) and the episode sums of the reward
  terms (``info["reward_terms"]``), recorded as means into the SB3 logger, so they appear in
  TensorBoard (``episode/*``, ``reward_terms/*``) and ``progress.csv``;
* :class:`Checkpoint` - model, VecNormalize statistics and (off-policy) the replay buffer every
  ``save_freq`` env steps, for ``--resume``;
* :class:`SeededEval` - SB3's ``EvalCallback`` on the same seeded episodes every time (so the
  learning curve compares like with like) that also logs the metrics of those episodes
  (``eval/*``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
from tqdm import tqdm

from truckgym.envs.episode import FAILURES

#: info["metrics"] entries logged at each episode end (name in the log, key, scale to the unit)
METRICS = (
    ("a_v", "a_v", 1.0),  # [m/s^2] seat total value, ISO 2631-1
    ("max_ltr", "max_ltr", 1.0),  # [-]
    ("max_ltr_axle", "max_ltr_axle", 1.0),  # [-] largest axle
    ("max_sideslip_deg", "max_sideslip", 180.0 / math.pi),  # [deg]
    ("max_brake_temperature", "max_brake_temperature", 1.0),  # [C]
    ("mean_speed_kmh", "mean_speed", 3.6),  # [km/h]
    ("mean_downhill_speed_kmh", "mean_downhill_speed", 3.6),  # [km/h]
    ("max_speed_kmh", "max_speed", 3.6),  # [km/h]
    ("distance", "distance", 1.0),  # [m]
)


def metric_values(info: dict) -> dict[str, float]:
    """The logged metrics of one finished episode (from its last info)."""
    out: dict[str, float] = {}
    m = info.get("metrics") or {}
    for name, key, scale in METRICS:
        v = m.get(key)
        if v is None:
            continue
        v = max(v) if isinstance(v, (tuple, list)) else v
        out[name] = float(v) * scale
    a_w = m.get("a_w")
    if a_w is not None:
        out["a_w_z"] = float(a_w[2])  # [m/s^2] vertical seat r.m.s.
    reason = info.get("termination")
    out["completed"] = float(reason == "end")
    out["failed"] = float(reason in FAILURES)
    out["truncated"] = float(bool(info.get("TimeLimit.truncated", reason is None)))
    return out


class ProgressBar(BaseCallback):
    """A tqdm progress bar over the run's timesteps."""

    def __init__(self, total: int, initial: int = 0):
        super().__init__()
        self._total, self._initial, self._bar = total, initial, None

    def _on_training_start(self) -> None:
        self._bar = tqdm(
            total=self._total,
            initial=self._initial,
            desc="training",
            unit="step",
            disable=None,
            dynamic_ncols=True,
        )

    def _on_step(self) -> bool:
        if self._bar is not None:
            self._bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None


class EpisodeMetrics(BaseCallback):
    """Comfort, safety and end-reason statistics of the training episodes (logger means)."""

    def __init__(self, prefix: str = "episode"):
        super().__init__()
        self.prefix = prefix
        self._terms: list[dict[str, float]] = []
        self.episodes = 0

    def _on_training_start(self) -> None:
        self._terms = [{} for _ in range(self.training_env.num_envs)]

    def _on_step(self) -> bool:
        infos, dones = self.locals["infos"], self.locals["dones"]
        for i, (info, done) in enumerate(zip(infos, dones, strict=True)):
            acc = self._terms[i]
            for k, v in (info.get("reward_terms") or {}).items():
                acc[k] = acc.get(k, 0.0) + v
            if not done:
                continue
            self.episodes += 1
            for name, v in metric_values(info).items():
                self.logger.record_mean(f"{self.prefix}/{name}", v)
            for k, v in acc.items():
                self.logger.record_mean(f"reward_terms/{k}", v)
            self._terms[i] = {}
        return True


class Checkpoint(BaseCallback):
    """Save ``model_{n}_steps.zip`` (and the VecNormalize statistics, and for off-policy
    algorithms the latest replay buffer) every ``save_freq`` env steps into ``path``."""

    def __init__(self, save_freq: int, path: str | Path):
        super().__init__()
        self.save_freq, self.path = int(save_freq), Path(path)
        self._next = 0

    def _on_training_start(self) -> None:
        self.path.mkdir(parents=True, exist_ok=True)
        self._next = (self.num_timesteps // self.save_freq + 1) * self.save_freq

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.save_freq
            self.save(self.num_timesteps)
        return True

    def save(self, steps: int) -> Path:
        path = self.path / f"model_{steps}_steps.zip"
        self.model.save(path)
        vn = self.model.get_vec_normalize_env()
        if vn is not None:
            vn.save(self.path / f"vecnormalize_{steps}_steps.pkl")
        if hasattr(self.model, "replay_buffer") and self.model.replay_buffer is not None:
            self.model.save_replay_buffer(self.path / "replay_buffer.pkl")
        return path


def latest_checkpoint(path: str | Path) -> tuple[Path, Path | None, int] | None:
    """(model zip, VecNormalize pickle or None, steps) of the newest checkpoint in ``path``."""
    best = None
    for p in Path(path).glob("model_*_steps.zip"):
        try:
            n = int(p.stem.split("_")[1])
        except (IndexError, ValueError):
            continue
        if best is None or n > best[2]:
            vn = p.with_name(f"vecnormalize_{n}_steps.pkl")
            best = (p, vn if vn.is_file() else None, n)
    return best


class SeededEval(EvalCallback):
    """``EvalCallback`` whose evaluations all run the same seeded episodes and also log the
    comfort and safety metrics of those episodes (``eval/a_v``, ``eval/completed``, ...)."""

    def __init__(self, eval_env, *, eval_seed: int, **kwargs):
        super().__init__(eval_env, **kwargs)
        self.eval_seed = int(eval_seed)
        self.eval_metrics: list[dict[str, float]] = []  # of the last evaluation

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self.eval_env.seed(self.eval_seed)
            self.eval_metrics = []
        return super()._on_step()

    def _log_success_callback(self, locals_: dict, globals_: dict) -> None:
        super()._log_success_callback(locals_, globals_)
        if locals_["done"]:
            values = metric_values(locals_["info"])
            self.eval_metrics.append(values)
            for name, v in values.items():
                self.logger.record_mean(f"eval/{name}", v)


def mean_metrics(rows: list[dict[str, float]]) -> dict[str, float]:
    keys = sorted({k for r in rows for k in r})
    return {k: float(np.mean([r[k] for r in rows if k in r])) for k in keys}


__all__ = [
    "METRICS",
    "Checkpoint",
    "EpisodeMetrics",
    "ProgressBar",
    "SeededEval",
    "latest_checkpoint",
    "metric_values",
]
