"""ActionRepeat: rewards and reward terms summed over the held steps, episode ends respected;
the SB3 adapter holds its actions as long as the training did."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import truckgym  # noqa: F401
from truckgym.agents.controllers import PolicyController
from truckgym.agents.wrappers import ActionRepeat
from truckgym.envs.observation import N_FEATURES


def test_action_repeat_sums_rewards_and_terms():
    a = np.array([0.0], dtype=np.float32)
    plain = gym.make("truckgym/LongDownhill-v0", action_mode="target_speed", max_episode_steps=25)
    held = ActionRepeat(
        gym.make("truckgym/LongDownhill-v0", action_mode="target_speed", max_episode_steps=25),
        repeat=10,
    )
    try:
        plain.reset(seed=4)
        held.reset(seed=4)
        rewards, terms = [], []
        for _ in range(10):
            obs_p, r, *_, info_p = plain.step(a)
            rewards.append(r)
            terms.append(info_p["reward_terms"])
        obs_h, r_h, *_, info_h = held.step(a)
        assert np.array_equal(obs_h, obs_p)
        assert r_h == pytest.approx(sum(rewards))
        for k in terms[0]:
            assert info_h["reward_terms"][k] == pytest.approx(sum(t[k] for t in terms))
        held.step(a)
        *_, trunc, info = held.step(a)  # 5 steps left of 25: stops at the time limit
        assert trunc and info["metrics"]["time"] == pytest.approx(2.5)
    finally:
        plain.close()
        held.close()
    with pytest.raises(ValueError, match="repeat must be an integer >= 1"):
        ActionRepeat(gym.make("CartPole-v1"), repeat=0)


def test_the_adapter_holds_its_action(tiny_run):
    _, out = tiny_run
    ctrl = PolicyController.load(out / "model.zip")
    assert ctrl.action_repeat == 1
    ctrl.action_repeat = 3
    calls = []
    predict = ctrl.model.predict

    def counting(obs, deterministic=True):
        calls.append(1)
        return predict(obs, deterministic=deterministic)

    ctrl.model.predict = counting
    obs = np.zeros(N_FEATURES, dtype=np.float32)
    actions = [ctrl.act(obs, {}) for _ in range(7)]
    assert len(calls) == 3 and all(np.array_equal(x, actions[0]) for x in actions)
    ctrl.reset(0)
    ctrl.act(obs, {})
    assert len(calls) == 4
