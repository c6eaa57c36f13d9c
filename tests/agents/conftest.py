"""Helpers for the agents tests: a tiny PPO run shared by the tests that need a trained model."""

from __future__ import annotations

import pytest

#: a training run small enough for the fast tests: 2 x 64 steps, episodes of 40 steps
TINY = {
    "timesteps": 128,
    "n_envs": 2,
    "vec_env": "dummy",
    "hyperparams": ["n_steps=64", "batch_size=64", "n_epochs=1"],
    "env_kwargs": ["max_episode_steps=40"],
    "eval_freq": 128,
    "eval_episodes": 1,
    "checkpoint_freq": 64,
    "action_repeat": 1,  # the packaged PPO file holds actions for 10 steps; not here
    "progress": False,
}


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory):
    """(summary, output directory) of a tiny PPO run on LongDownhill-v0 (target_speed)."""
    from truckgym.agents import train

    out = tmp_path_factory.mktemp("tiny_ppo")
    summary = train.run(out=str(out), **TINY)
    return summary, out
