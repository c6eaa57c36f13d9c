"""Registration: the ids exist after ``import truckgym``, with string entry points, time limits,
and without importing the simulation."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym

import truckgym
from truckgym.envs.downhill import LongDownhillEnv, RandomHighwayEnv
from truckgym.envs.registration import (
    ENVIRONMENTS,
    V1_DEFAULTS,
    VERSIONS,
    register_envs,
    registered_ids,
)


def test_ids_are_registered_with_string_entry_points_and_time_limits():
    assert truckgym.__version__
    for env_id, (entry_point, steps) in ENVIRONMENTS.items():
        spec = gym.spec(env_id)
        assert isinstance(spec.entry_point, str) and spec.entry_point == entry_point
        assert spec.max_episode_steps == steps
        assert spec.namespace == "truckgym" and spec.version == 0
    for env_id, (entry_point, steps, kwargs) in VERSIONS.items():
        spec = gym.spec(env_id)
        assert spec.entry_point == entry_point and spec.max_episode_steps == steps
        assert spec.version == 1 and spec.kwargs == kwargs == V1_DEFAULTS
    register_envs()  # idempotent: no "already registered" error or warning
    assert set(registered_ids()) <= set(gym.registry)
    assert registered_ids() == (
        "truckgym/LongDownhill-v0",
        "truckgym/RandomHighway-v0",
        "truckgym/LongDownhill-v1",
        "truckgym/RandomHighway-v1",
    )


def test_import_truckgym_registers_without_importing_pybullet():
    code = (
        "import sys, truckgym, gymnasium as gym\n"
        "assert 'truckgym/LongDownhill-v0' in gym.registry\n"
        "assert 'truckgym/LongDownhill-v1' in gym.registry\n"
        "heavy = [m for m in ('pybullet', 'numba', 'truckgym.envs.vehicle', 'truckgym.envs.roads')"
        " if m in sys.modules]\n"
        "assert not heavy, heavy\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def test_make_builds_the_env_classes_behind_the_time_limit(make):
    env = make(gym.make, "truckgym/LongDownhill-v0")
    assert isinstance(env.unwrapped, LongDownhillEnv)
    assert isinstance(env, gym.wrappers.TimeLimit) or any(
        isinstance(w, gym.wrappers.TimeLimit) for w in _wrappers(env)
    )
    env = make(gym.make, "truckgym/RandomHighway-v0", max_episode_steps=7)
    assert isinstance(env.unwrapped, RandomHighwayEnv)
    env.reset(seed=0)
    truncated = [env.step(env.action_space.sample() * 0.0)[3] for _ in range(7)]
    assert truncated == [False] * 6 + [True]  # the time limit truncates, the env never does


def _wrappers(env):
    while isinstance(env, gym.Wrapper):
        yield env
        env = env.env
