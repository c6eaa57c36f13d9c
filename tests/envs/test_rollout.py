"""One rollout: how it ends, its hooks and its record (a stand-in env), and the env's physics-rate
hook (the real env: one call per physics sub-step, nothing changed by watching)."""

from __future__ import annotations

from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

from truckgym.envs.downhill import LongDownhillEnv
from truckgym.envs.rollout import rollout


class _Env(gym.Env):
    """Stands in for a truckgym env: ``n_sub`` physics states per step, 1 m per step, ends
    (``reason``) after ``end`` steps; the hook attribute as TruckEnv has it."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def __init__(self, end=5, reason="end", n_sub=3):
        self.end, self.reason, self.n_sub = end, reason, n_sub
        self.on_substep = None
        self.k = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.k, self.options = 0, options
        return np.zeros(1, np.float32), {"station": 0.0}

    def step(self, action):
        for i in range(self.n_sub):
            if self.on_substep is not None:
                self.on_substep(SimpleNamespace(k=self.k, i=i))
        self.k += 1
        done = self.k >= self.end
        info = {
            "station": float(self.k),
            "termination": self.reason if done else None,
            "metrics": {"distance": float(self.k)},
        }
        return np.full(1, self.k, np.float32), 1.0, done, False, info


class _Hold:
    action_mode, name = "target_speed", "hold"

    def __init__(self, a=0.0):
        self.a, self.seeds = a, []

    def reset(self, seed=None):
        self.seeds.append(seed)

    def act(self, obs, info):
        return np.array([self.a], np.float32)


def test_a_rollout_runs_to_the_envs_end_and_records_it():
    env, ctrl = _Env(end=5, reason="rollover"), _Hold()
    seen, subs, resets = [], [], []
    rec = rollout(
        env,
        ctrl,
        lambda *a: seen.append(a[4]["station"]),
        subs.append,
        seed=3,
        options={"road_seed": 1},
        on_reset=lambda o, i: resets.append(i),
    )
    assert rec.reason == "rollover" and not rec.completed and rec.steps == 5
    assert rec.episode_return == 5.0 and rec.seed == 3 and ctrl.seeds == [3]
    assert rec.metrics == {"distance": 5.0} and rec.wall_time > 0.0
    assert seen == [1.0, 2.0, 3.0, 4.0, 5.0]  # every step, the last one included
    assert len(subs) == 15 and resets == [{"station": 0.0}] and env.options == {"road_seed": 1}
    assert env.on_substep is None  # the hook before the rollout is put back


def test_a_rollout_stops_on_request_on_a_time_limit_or_after_max_steps():
    assert rollout(_Env(end=9), _Hold(), lambda *a: a[4]["station"] >= 2).reason == "stopped"
    rec = rollout(gym.wrappers.TimeLimit(_Env(end=9), 4), _Hold())
    assert rec.reason == "time_limit" and rec.steps == 4
    rec = rollout(_Env(end=9), _Hold(), max_steps=3)
    assert rec.reason == "timeout" and rec.steps == 3
    # the env's end wins over a stop asked on the same step
    assert rollout(_Env(end=1), _Hold(), lambda *a: True).reason == "end"
    with pytest.raises(ValueError, match="max_steps"):
        rollout(_Env(), _Hold(), max_steps=-1)


def test_an_action_outside_the_space_names_the_controller():
    env = _Env()
    env.on_substep = before = object()
    with pytest.raises(ValueError, match="controller 'hold' gave action"):
        rollout(env, _Hold(2.0), on_substep=print)
    assert env.on_substep is before  # put back on an error too


def test_the_physics_hook_sees_every_sub_step_and_changes_nothing(make):
    env = make(LongDownhillEnv, action_mode="target_speed", control_hz=10.0)
    plain = rollout(env, _Hold(-0.2), seed=4, max_steps=12)
    states = []
    watched = rollout(env, _Hold(-0.2), seed=4, max_steps=12, on_substep=states.append)
    assert len(states) == 12 * round(env.physics_hz / env.control_hz)
    assert states[-1].speed == watched.info["speed"]  # the step's last sub-step
    assert watched.info["metrics"] == plain.info["metrics"]  # bit for bit
    assert watched.episode_return == plain.episode_return
    assert env.on_substep is None


def test_an_error_in_the_physics_hook_is_not_taken_for_a_numerical_end(make):
    env = make(LongDownhillEnv)
    env.reset(seed=0)

    def bad(state):
        raise ValueError("the hook's own bug")

    env.on_substep = bad
    with pytest.raises(ValueError, match="the hook's own bug"):
        env.step(np.zeros(2, np.float32))
