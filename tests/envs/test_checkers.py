"""Gymnasium's and stable-baselines3's environment checkers pass, with warnings as errors."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.utils.passive_env_checker import env_render_passive_checker
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from truckgym.envs.registration import ENVIRONMENTS, VERSIONS
from truckgym.envs.render import display_available
from truckgym.envs.spec import ACTION_MODES

IDS = sorted(ENVIRONMENTS)
#: (id, action mode): every mode on the -v0 ids, the -v1 ids with their own default
CASES = [(i, m) for i in IDS for m in ACTION_MODES] + [(i, None) for i in sorted(VERSIONS)]


@pytest.mark.parametrize(("env_id", "action_mode"), CASES)
def test_gymnasium_check_env_passes_without_warnings(make, env_id, action_mode):
    kwargs = {} if action_mode is None else {"action_mode": action_mode}
    env = make(gym.make, env_id, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # The render check makes the env once per declared render mode; "human" opens the
        # PyBullet GUI, which needs a display (test_rgb_array_render_passes_the_checker covers
        # rgb_array on headless machines).
        check_env(env.unwrapped, skip_render_check=not display_available())


@pytest.mark.parametrize("env_id", [*IDS, *sorted(VERSIONS)])
def test_sb3_check_env_passes_without_warnings(make, env_id):
    env = make(gym.make, env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env.unwrapped, warn=True)


def test_rgb_array_render_passes_the_checker(make):
    env = make(gym.make, IDS[0], render_mode="rgb_array")
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env_render_passive_checker(env.unwrapped)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 10.0  # a picture (road, verge, truck, sky), not a blank
