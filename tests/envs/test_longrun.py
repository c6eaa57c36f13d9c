"""Long random-action rollouts and SB3 vectorised envs (slow)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from truckgym.envs.episode import REASONS
from truckgym.envs.observation import N_FEATURES
from truckgym.envs.registration import registered_ids


@pytest.mark.slow
@pytest.mark.parametrize("env_id", registered_ids())
def test_a_1000_step_random_rollout_is_finite(make, env_id):
    env = make(
        gym.make,
        env_id,
        roughness_classes=("A", "C", "E"),
        adhesion_choices=("dry_asphalt", "wet_asphalt", "snow"),
    )
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    ends = []
    for _ in range(1000):
        obs, reward, term, trunc, info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and obs in env.observation_space
        assert np.isfinite(reward) and all(np.isfinite(v) for v in info["reward_terms"].values())
        m = info["metrics"]
        assert np.isfinite(m["a_v"]) and np.isfinite(m["max_ltr"])
        if term or trunc:
            ends.append(info["termination"])
            obs, _ = env.reset()
    assert all(r in REASONS for r in ends if r is not None)


@pytest.mark.slow
def test_sb3_subproc_vec_env_of_two_steps():
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    # "module:id": the workers import truckgym (and register the ids) before making the env
    vec = make_vec_env(
        "truckgym:truckgym/LongDownhill-v0", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv
    )
    try:
        obs = vec.reset()
        assert obs.shape == (2, N_FEATURES)
        for _ in range(20):
            obs, _, _, infos = vec.step(np.array([[0.2, 0.0], [0.2, 0.0]], np.float32))
        assert np.all(np.isfinite(obs)) and len(infos) == 2
        assert not np.array_equal(obs[0], obs[1])  # seeded differently
    finally:
        vec.close()
