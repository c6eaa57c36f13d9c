"""Bad arguments and bad actions raise ValueError naming the argument."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from truckgym.envs.downhill import CustomRoadEnv, LongDownhillEnv, RandomHighwayEnv


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"slope": 0.5}, r"slope must be in \(0, 0.12\]"),
        ({"slope": 0.0}, "slope must be in"),
        ({"slope": None}, "slope must be a grade"),
        ({"descent_length": 100.0}, r"descent_length must be in \[500, 40000\], got 100"),
        ({"descent_length": float("nan")}, "descent_length must be in"),
        ({"descent_length": "long"}, "descent_length must be a number"),
        ({"roughness_class": "Z"}, "roughness_class must be one of A, B"),
        ({"adhesion": "lava"}, "adhesion must be one of"),
        ({"adhesion": 2.0}, r"adhesion theta must be in \(0, 1.2\]"),
        ({"slope_range": (0.1, 0.05)}, "slope_range must have low <= high"),
        ({"slope_range": 0.05}, r"slope_range must be a \(low, high\) pair"),
        ({"roughness_classes": ("B", "Q")}, r"roughness_classes\[1\] must be one of"),
        ({"adhesion_choices": ()}, "adhesion_choices must hold at least one choice"),
        ({"initial_speed_range": (50.0, 200.0)}, r"initial_speed_range\[1\] must be in"),
        ({"brake_temperature_range": (20.0, 500.0)}, r"brake_temperature_range\[1\] must be in"),
        ({"tire_model": "rubber"}, "tire_model must be one of"),
        ({"control_hz": 7.0}, "control_hz must divide physics_hz"),
        ({"control_hz": 0.0}, r"control_hz must be in \(0"),
        ({"physics_hz": 10.0}, "physics_hz must be in"),
        ({"action_mode": "steer"}, "action_mode must be one of"),
        ({"reward_weights": {"bogus": 1.0}}, "reward_weights has unknown fields"),
        ({"render_mode": "ascii"}, "render_mode must be None or one of"),
        ({"foo": 1}, r"unknown argument\(s\) \['foo'\]"),
    ],
)
def test_bad_arguments_raise_naming_the_argument(kwargs, message):
    with pytest.raises(ValueError, match=message):
        LongDownhillEnv(**kwargs)


def test_bad_arguments_raise_through_gymnasium_make_and_for_every_env(roads):
    with pytest.raises(ValueError, match="slope must be in"):
        gym.make("truckgym/LongDownhill-v0", slope=1.0)
    with pytest.raises(ValueError, match="unknown argument"):
        gym.make("truckgym/RandomHighway-v0", road="paper")
    with pytest.raises(ValueError, match="slope_range"):
        RandomHighwayEnv(slope_range=(0.0, 0.05))
    with pytest.raises(ValueError, match="road_spec must be a RoadSpec"):
        CustomRoadEnv("paper")
    with pytest.raises(ValueError, match="too short"):
        CustomRoadEnv(roads.straight(30.0)).reset(seed=0)


@pytest.mark.parametrize(
    ("env", "kwargs"),
    [
        (RandomHighwayEnv, {"descent_length": 3000.0}),
        (RandomHighwayEnv, {"height_difference": 300.0}),
        (CustomRoadEnv, {"roughness_class": "C"}),
        (CustomRoadEnv, {"slope_range": (0.02, 0.04)}),
    ],
)
def test_another_envs_road_argument_is_refused_not_ignored(roads, env, kwargs):
    """A road argument that this env's road does not take would otherwise be dropped in
    silence: a sweep that sets it would believe it ran what it asked for."""
    args = (roads.straight(600.0),) if env is CustomRoadEnv else ()
    with pytest.raises(ValueError, match=rf"unknown argument\(s\) \['{next(iter(kwargs))}'\]"):
        env(*args, **kwargs)


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (np.zeros(3), r"action must have shape \(2,\)"),
        (np.zeros((1, 2)), r"action must have shape \(2,\)"),
        (np.array([np.nan, 0.0]), "action must be finite and in"),
        (np.array([0.0, np.inf]), "action must be finite and in"),
        (np.array([1.5, 0.0]), r"action must be finite and in \[-1, 1\]"),
        ("full", "action must be numeric"),
    ],
)
def test_bad_actions_raise_naming_the_action(make, action, message):
    env = make(LongDownhillEnv)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


def test_target_speed_actions_have_one_component_and_reset_takes_only_a_road_seed(make):
    env = make(LongDownhillEnv, action_mode="target_speed")
    env.reset(seed=0, options={})
    with pytest.raises(ValueError, match=r"action must have shape \(1,\)"):
        env.step(np.zeros(2))
    with pytest.raises(ValueError, match=r"options takes only 'road_seed', got \['slope'\]"):
        env.reset(options={"slope": 0.1})
    for bad in (-1, 1.5, "3", True):
        with pytest.raises(ValueError, match=r"options\['road_seed'\] must be an integer"):
            env.reset(options={"road_seed": bad})


def test_a_road_seed_gives_the_same_road_whatever_the_episode_seed(make):
    env = make(LongDownhillEnv)
    env.reset(seed=0, options={"road_seed": 5})
    profile = env.unwrapped.road.profiles.copy()
    env.reset(seed=1, options={"road_seed": 5})
    assert np.array_equal(env.unwrapped.road.profiles, profile)  # the road of seed 5
    drawn = env.unwrapped.np_random.bit_generator.state
    env.reset(seed=1)
    assert not np.array_equal(env.unwrapped.road.profiles, profile)  # seed 1's own road
    # the episode's generator made the same draws either way (the road seed among them)
    assert env.unwrapped.np_random.bit_generator.state == drawn
