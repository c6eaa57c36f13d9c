"""The long-downgrade suites of ``assets/agents/suites.yaml``: loadable by the benchmark, within
the issue's ranges, the held-out one disjoint from training, and every group makes an env."""

from __future__ import annotations

import argparse
import math

import gymnasium as gym
import numpy as np
import pytest
import yaml

from truckgym.agents.benchmark import SUITES_ASSET, add_arguments, load_suite
from truckgym.assets import asset
from truckgym.envs.spec import descent_action_of

SUITES = ("long_downgrade_train", "long_downgrade_heldout", "long_downgrade_validation")
#: what makes a scenario a combination (the rest is the time limit)
KEYS = (
    "vehicle",
    "payload",
    "slope",
    "height_difference",
    "adhesion",
    "roughness_class",
    "emergency_stop_at",
)


def _groups(name: str) -> list[int]:
    """Index of the first scenario of each group of suite ``name``."""
    doc = yaml.safe_load(asset(SUITES_ASSET).read_text())[name]
    starts, k = [], 0
    for g in doc["groups"]:
        starts.append(k)
        k += math.prod(len(v) for v in (g.get("grid") or {}).values())
    return starts


def _combination(sc) -> tuple:
    return (sc.env, *(sc.kwargs.get(k) for k in KEYS))


def test_the_suites_cover_the_ranges_and_the_held_out_one_is_new():
    train, held, val = (load_suite(n) for n in SUITES)
    for scenarios in (train, held, val):
        kw = [s.kwargs for s in scenarios]
        vehicles = {k["vehicle"] for k in kw}
        assert vehicles == {"rigid_6x4_exhaust", "rigid_6x4_retarder", "tractor_semitrailer_6axle"}
        assert all(0.5 <= k["payload"] <= 1.3 for k in kw)
        assert all(0.03 <= k["slope"] <= 0.10 for k in kw)
        assert all(150 <= k["height_difference"] <= 600 for k in kw)
        assert {k["adhesion"] for k in kw} == {"dry_asphalt", "wet_asphalt"}
        stops = [k.get("emergency_stop_at") for k in kw]
        assert "bottom" in stops and None in stops  # the stop on part of the episodes
        for k in kw:  # a time limit for the longest road at the registered 22 km/h mean
            road = 1720.0 + k["height_difference"] / k["slope"]  # [m] the paper road
            assert 1.6 * road <= k["max_episode_steps"]
    for scenarios in (train, held):
        assert {s.kwargs["roughness_class"] for s in scenarios} == {"A", "B", "C"}
    # the held-out suite is new to training and to the choice of the shipped seed
    for a, b in ((train, held), (train, val), (held, val)):
        assert not {s.seed for s in a} & {s.seed for s in b}
        assert not {_combination(s) for s in a} & {_combination(s) for s in b}


@pytest.mark.parametrize(
    ("suite", "group"),
    [(n, i) for n in SUITES for i in range(len(_groups(n)))],
)
def test_every_group_makes_an_env_that_steps(make, suite, group):
    sc = load_suite(suite)[_groups(suite)[group]]
    env = make(gym.make, sc.env, **sc.kwargs)
    obs, info = env.reset(seed=sc.seed)
    assert info["vehicle"]["name"] == sc.kwargs["vehicle"]
    for _ in range(2):
        obs, reward, *_ = env.step(descent_action_of(50.0))
        assert obs in env.observation_space and np.isfinite(reward)


def test_the_benchmark_command_takes_the_suites():
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    for name in SUITES:
        assert parser.parse_args(["--suite", name]).suite == name
        assert load_suite(name)[0].env == "truckgym/LongDownhill-v1"


def test_the_descent_probe_is_the_learnt_limits_descents_with_seeds_of_its_own():
    """``descent_300m``: the exhaust rigid at rated payload on learnt-limits' 300 m descents
    with the stop at the bottom, time for the longest at 22 km/h, no seed of another suite."""
    probe = load_suite("descent_300m")
    assert [s.kwargs["slope"] for s in probe] == [0.04, 0.07, 0.10]
    for s in probe:
        k = s.kwargs
        assert (k["vehicle"], k["payload"], k["height_difference"]) == (
            "rigid_6x4_exhaust",
            1.0,
            300,
        )
        assert k["emergency_stop_at"] == "bottom"
        assert 1.6 * (1720.0 + k["height_difference"] / k["slope"]) <= k["max_episode_steps"]
    others = {s.seed for n in SUITES for s in load_suite(n)}
    assert not {s.seed for s in probe} & others
