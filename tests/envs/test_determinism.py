"""Determinism: same seed and actions give bit-identical episodes; seeds matter; one RNG."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import data_equivalence

from truckgym.envs.downhill import CustomRoadEnv, LongDownhillEnv


def _episode(env, seed, actions):
    obs, info = env.reset(seed=seed)
    out = [(obs, None, info)]
    for a in actions:
        obs, reward, term, trunc, info = env.step(a)
        out.append((obs, reward, info))
        if term or trunc:
            break
    return out


def test_same_seed_and_actions_give_a_bit_identical_episode(make, roads):
    spec = roads.straight(250.0, road_class="C")
    actions = np.random.default_rng(1).uniform(-0.2, 1.0, size=(400, 2)).astype(np.float32)
    a = _episode(make(CustomRoadEnv, spec, initial_speed_range=(50, 60)), 3, actions)
    b = _episode(make(CustomRoadEnv, spec, initial_speed_range=(50, 60)), 3, actions)
    assert a[-1][2]["termination"] == "end"  # a whole episode
    assert len(a) == len(b)
    for (oa, ra, ia), (ob, rb, ib) in zip(a, b, strict=True):
        assert oa.tobytes() == ob.tobytes()
        assert ra == rb
        assert data_equivalence(ia, ib, exact=True)


def test_different_seeds_give_different_episodes(make):
    env = make(LongDownhillEnv)
    a = np.array([0.2, 0.0], dtype=np.float32)
    o0, _ = env.reset(seed=0)
    r0 = [env.step(a)[1] for _ in range(5)]
    o1, _ = env.reset(seed=1)
    r1 = [env.step(a)[1] for _ in range(5)]
    assert not np.array_equal(o0, o1)  # initial speed
    assert r0 != r1


def test_a_seeded_reset_does_not_depend_on_the_history(make):
    """reset(seed=s) gives the road (roughness realisation) and state of seed s, whether the
    env is fresh or has run other seeds before (the road is reused only when that is exact)."""
    a = make(LongDownhillEnv)
    a.reset(seed=5)
    a.step(np.zeros(2, dtype=np.float32))
    obs_a, _ = a.reset(seed=7)
    b = make(LongDownhillEnv)
    obs_b, _ = b.reset(seed=7)
    assert obs_a.tobytes() == obs_b.tobytes()
    assert np.array_equal(a.road.profiles, b.road.profiles)
    road = a.road
    a.reset()  # unseeded, same scenario: the very same road
    assert a.road is road


def test_no_global_numpy_random_state_is_used(make):
    # the legacy global generator is exactly what must stay untouched
    np.random.seed(1234)  # noqa: NPY002
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    env = make(gym.make, "truckgym/RandomHighway-v0", slope_range=(0.02, 0.05))
    env.reset(seed=0)
    for _ in range(3):
        env.step(env.action_space.sample())
    env.reset()
    assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002


def test_pickle_round_trip_gives_an_equivalent_env(make):
    env = make(
        LongDownhillEnv,
        slope=0.08,
        roughness_class="C",
        action_mode="target_speed",
        reward_weights={"comfort": 0.5},
    )
    clone = pickle.loads(pickle.dumps(env))
    make(lambda: clone)  # closed after the test
    assert type(clone) is LongDownhillEnv and clone.client_id != env.client_id
    assert clone.action_mode == "target_speed" and clone.action_space == env.action_space
    a = np.array([0.1], dtype=np.float32)
    o1, _ = env.reset(seed=2)
    o2, _ = clone.reset(seed=2)
    assert o1.tobytes() == o2.tobytes()
    s1, s2 = env.step(a), clone.step(a)
    assert s1[0].tobytes() == s2[0].tobytes() and s1[1] == s2[1]
    assert s1[4]["reward_terms"] == s2[4]["reward_terms"]
