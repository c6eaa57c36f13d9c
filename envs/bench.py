"""Speed of the Gymnasium environments: steps per second, cost per part, reset time, memory.

Four measurements on ``truckgym/LongDownhill-v0`` (10 Hz control unless told otherwise):

1. one env: env steps per second with a constant pedal action, and the cost of one env step
   split into the vehicle physics (``Vehicle.step``, ``physics_hz / control_hz`` calls), the
   ISO 2631 comfort meter (``ComfortMeter.update_chunk``), the driver (path follower) and the
   rest of the env (observation, reward, termination, bookkeeping); the parts are timed by
   wrapping those calls, so the split costs a few microseconds of its own;
2. an SB3 ``SubprocVecEnv`` of 2 envs: env steps per second summed over both, best and median
   of timed rounds like the one-env figure;
3. reset time with the same scenario (the road and truck are reused) and with a scenario that
   changes every episode (``slope_range``: a new road each reset);
4. resident memory growth over each of those reset series.
"""

from __future__ import annotations

import argparse
import functools
import logging
import time

import numpy as np
from tqdm import tqdm

from truckgym._system import rss_mb

log = logging.getLogger(__name__)
ENV_ID = "truckgym/LongDownhill-v0"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--steps", type=int, default=2000, help="timed env steps, one env")
    parser.add_argument(
        "--vec-steps", type=int, default=500, help="timed steps of the SubprocVecEnv of 2 (0: skip)"
    )
    parser.add_argument("--resets", type=int, default=1000, help="resets per reset series")
    parser.add_argument("--tire-model", default="lugre", help="tire model of the truck")
    parser.add_argument("--control-hz", type=float, default=10.0, help="agent rate [Hz]")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first reset")


class _Timer:
    """Wraps a bound method and accumulates the time spent in it [s]."""

    def __init__(self, obj, name: str):
        self.total = 0.0
        self._f = getattr(obj, name)
        setattr(obj, name, self)

    def __call__(self, *args, **kwargs):
        t0 = time.perf_counter()
        out = self._f(*args, **kwargs)
        self.total += time.perf_counter() - t0
        return out


def _action(env) -> np.ndarray:
    # light throttle, retarder half on: keeps the truck rolling on the level and the descent
    return (
        np.array([0.1, 0.0], dtype=np.float32)
        if env.action_space.shape == (2,)
        else (np.array([0.0], dtype=np.float32))
    )


def _make(**kwargs):
    """``gymnasium.make`` of :data:`ENV_ID`; a module-level function, so that SubprocVecEnv's
    workers import truckgym (and with it the registration) when they unpickle it."""
    import gymnasium as gym

    import truckgym  # noqa: F401 - registers the ids

    return gym.make(ENV_ID, **kwargs)


def _rounds(env, a, steps: int, rounds: int) -> list[float]:
    """Seconds per env step in each of ``rounds`` blocks of ``steps / rounds`` steps."""
    per_round = max(1, steps // rounds)
    out = []
    for _ in tqdm(range(rounds), desc="timing rounds", disable=None):
        t0 = time.perf_counter()
        for _ in range(per_round):
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        out.append((time.perf_counter() - t0) / per_round)
    return out


def _single(steps: int, seed: int, rounds: int = 10, **kwargs) -> dict:
    env = _make(**kwargs)
    try:
        u = env.unwrapped
        env.reset(seed=seed)
        a = _action(env)
        for _ in range(20):  # warm-up: numba kernels, caches
            env.step(a)
        # the rate with nothing wrapped, best and median round (the machine is shared)
        times = _rounds(env, a, steps, rounds)
        best, median = min(times), float(np.median(times))
        env.reset(seed=seed)
        # then the split, with the parts wrapped by timers (which cost a little themselves)
        vehicle, comfort = _Timer(u.vehicle, "step"), _Timer(u._meter, "update_chunk")
        drivers = [_Timer(u._follower, "steer")]
        n_sub = u._n_sub
        t0 = time.perf_counter()
        done = 0
        for _ in tqdm(range(steps), desc="env steps, parts timed", disable=None):
            _, _, term, trunc, _ = env.step(a)
            done += 1
            if term or trunc:
                env.reset()
                if not isinstance(u._follower.steer, _Timer):  # a new road, a new follower
                    drivers.append(_Timer(u._follower, "steer"))
        elapsed = time.perf_counter() - t0
    finally:
        env.close()
    per = {
        "vehicle": vehicle.total / done * 1e6,
        "comfort": comfort.total / done * 1e6,
        "driver": sum(d.total for d in drivers) / done * 1e6,
    }
    total = elapsed / done * 1e6
    out = {
        "steps_per_s": 1.0 / best,
        "steps_per_s_median": 1.0 / median,
        "us_per_step": best * 1e6,
        "us_per_step_timed": total,
        "us_vehicle": per["vehicle"],
        "us_per_physics_step": per["vehicle"] / n_sub,
        "us_comfort": per["comfort"],
        "us_driver": per["driver"],
        "us_env_rest": total - sum(per.values()),
        "real_time_factor": 1.0 / best / kwargs.get("control_hz", 10.0),
    }
    out["us_env_overhead"] = total - per["vehicle"]
    out["physics_steps_per_env_step"] = n_sub
    return out


def _vec(steps: int, seed: int, rounds: int = 5, **kwargs) -> tuple[float, float]:
    """Env steps per second summed over a ``SubprocVecEnv`` of 2: the best and the median of
    ``rounds`` blocks of ``steps / rounds`` vector steps, the statistics of the one-env figure
    (so that their ratio compares like with like on a shared machine)."""
    from stable_baselines3.common.vec_env import SubprocVecEnv

    vec = SubprocVecEnv([functools.partial(_make, **kwargs)] * 2)
    try:
        vec.seed(seed)
        vec.reset()
        a = np.tile(_action(vec), (2, 1))
        for _ in range(20):
            vec.step(a)
        per_round = max(1, steps // rounds)
        times = []
        for _ in tqdm(range(rounds), desc="vec env rounds", disable=None):
            t0 = time.perf_counter()
            for _ in range(per_round):
                vec.step(a)  # SubprocVecEnv resets finished envs itself
            times.append((time.perf_counter() - t0) / per_round)
        return 2.0 / min(times), 2.0 / float(np.median(times))
    finally:
        vec.close()


def _resets(n: int, seed: int, desc: str, **kwargs) -> tuple[float, float]:
    """Mean reset time [ms] and RSS growth [MB] over ``n`` resets (after one warm-up)."""
    env = _make(**kwargs)
    try:
        env.reset(seed=seed)
        env.step(_action(env))
        rss0 = rss_mb()
        t0 = time.perf_counter()
        for _ in tqdm(range(n), desc=desc, disable=None):
            env.reset()
        ms = (time.perf_counter() - t0) / n * 1e3
        return ms, rss_mb() - rss0
    finally:
        env.close()


def run(
    steps: int = 2000,
    vec_steps: int = 500,
    resets: int = 1000,
    tire_model: str = "lugre",
    control_hz: float = 10.0,
    seed: int = 0,
) -> dict:
    kw = {"tire_model": tire_model, "control_hz": control_hz}
    res = {"single": _single(steps, seed, **kw)}
    s = res["single"]
    log.info("%s, %s tires, %g Hz control:", ENV_ID, tire_model, control_hz)
    log.info(
        "  one env: %.0f env steps/s (%.1f x real time; median round %.0f /s), %.0f us "
        "per env step",
        s["steps_per_s"],
        s["real_time_factor"],
        s["steps_per_s_median"],
        s["us_per_step"],
    )
    log.info(
        "    parts (timed run, %.0f us per step): vehicle physics %.0f us (%.0f us per "
        "physics step), comfort meter %.0f us, driver %.0f us, rest of the env %.0f us",
        s["us_per_step_timed"],
        s["us_vehicle"],
        s["us_per_physics_step"],
        s["us_comfort"],
        s["us_driver"],
        s["us_env_rest"],
    )
    if vec_steps > 0:
        res["vec2_steps_per_s"], res["vec2_steps_per_s_median"] = _vec(vec_steps, seed, **kw)
        log.info(
            "  SubprocVecEnv of 2: %.0f env steps/s in total (median round %.0f /s)",
            res["vec2_steps_per_s"],
            res["vec2_steps_per_s_median"],
        )
    if resets > 0:
        same = _resets(resets, seed, "resets, same scenario", **kw)
        changed = _resets(resets, seed, "resets, new road each", slope_range=(0.02, 0.10), **kw)
        res["reset_same_ms"], res["rss_growth_same_mb"] = same
        res["reset_changed_ms"], res["rss_growth_changed_mb"] = changed
        log.info(
            "  reset: %.2f ms (same scenario), %.1f ms (new road each time)", same[0], changed[0]
        )
        log.info(
            "  RSS growth over %d resets: %.1f MB (same scenario), %.1f MB (new road)",
            resets,
            same[1],
            changed[1],
        )
    return res


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
