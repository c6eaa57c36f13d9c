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


def assert_loads_and_acts_deterministically(name: str, env, action_mode: str) -> None:
    """Two loads of the shipped reference ``name`` act alike, inside ``env``'s action space, for
    20 control steps from ``reset(seed=0)``; the env is closed afterwards."""
    import numpy as np

    from truckgym.agents.controllers import make_controller

    try:
        a, b = make_controller(name), make_controller(name)
        assert a.action_mode == action_mode and a.vecnormalize is not None
        a.check_spaces(env.observation_space, env.action_space)
        obs, info = env.reset(seed=0)
        for _ in range(20):
            x, y = a.act(obs, info), b.act(obs, info)
            assert np.array_equal(x, y) and env.action_space.contains(x)
            obs, *_, info = env.step(x)
    finally:
        env.close()
