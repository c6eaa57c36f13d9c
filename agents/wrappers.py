"""Gymnasium wrappers for training.

:class:`ActionRepeat` holds each agent action for ``repeat`` env steps. The ``target_speed``
action is a speed limit that the env's cruise controller approaches at a comfortable 0.5 m/s^2,
so a new, independently perturbed action every 0.1 s moves the truck's speed by at most
0.05 m/s: per-step exploration noise averages out before it reaches the state, and the policy
gradient sees almost nothing of it. Held for 1 s (``repeat=10`` at 10 Hz), an action can move
the speed by 0.5 m/s and its consequences are visible to the learner. Also usable as an RL Zoo
``env_wrapper`` (``truckgym.agents.wrappers.ActionRepeat: {repeat: 10}``).
"""

from __future__ import annotations

import gymnasium as gym


class ActionRepeat(gym.Wrapper):
    """Apply each action for ``repeat`` env steps (fewer if the episode ends). The reward is the
    sum over those steps, ``info["reward_terms"]`` the sums per term, the rest of ``info`` and the
    observation are the last step's."""

    def __init__(self, env: gym.Env, repeat: int = 10):
        if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
            raise ValueError(f"repeat must be an integer >= 1, got {repeat!r}")
        super().__init__(env)
        self.repeat = repeat

    def step(self, action):
        total, terms = 0.0, {}
        for _ in range(self.repeat):
            obs, reward, terminated, truncated, info = self.env.step(action)
            total += float(reward)
            for k, v in (info.get("reward_terms") or {}).items():
                terms[k] = terms.get(k, 0.0) + v
            if terminated or truncated:
                break
        if terms:
            info = {**info, "reward_terms": terms}
        return obs, total, terminated, truncated, info


__all__ = ["ActionRepeat"]
