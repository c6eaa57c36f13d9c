"""Physics through the env and every way an episode ends, forced by scenario choices."""

from __future__ import annotations

import numpy as np
import pytest

from truckgym.envs.downhill import CustomRoadEnv, LongDownhillEnv
from truckgym.envs.episode import episode_params
from truckgym.envs.reward import RewardWeights

FAILURE = RewardWeights.from_asset().failure


def _drive(env, action, steps, seed=0):
    obs, info = env.reset(seed=seed)
    action = np.asarray(action, dtype=np.float32)
    for k in range(steps):
        obs, reward, term, _, info = env.step(action)
        assert np.isfinite(reward) and obs in env.observation_space
        if term:
            return obs, reward, info, k + 1
        assert info["reward_terms"]["safety_failure"] == 0.0
    return obs, reward, info, steps


def test_full_brake_from_60_kmh_on_dry_asphalt_stops_the_truck(make):
    env = make(LongDownhillEnv, initial_speed_range=(60.0, 60.0))  # the level lead-in
    obs, _, info, n = _drive(env, [-1.0, -1.0], 80)
    assert n == 80 and info["termination"] is None  # standing still is not a failure
    assert abs(obs[0]) < 0.05  # [m/s]
    assert info["metrics"]["distance"] < 40.0  # [m] ~30 m from 60 km/h (docs/vehicle.md)
    assert obs[21:24].max() > 30.0  # [C] the drums warmed


def test_full_throttle_down_a_6_percent_grade_runs_away(make, roads):
    env = make(
        CustomRoadEnv,
        roads.straight(2500.0, road_class="B", slope=0.06),
        initial_speed_range=(80.0, 80.0),
    )
    obs, _, info, _ = _drive(env, [1.0, -1.0], 800)
    assert info["termination"] == "runaway"
    assert obs[0] * 3.6 > episode_params().runaway_speed
    assert info["reward_terms"]["safety_failure"] == -FAILURE


def test_too_fast_into_a_tight_curve_rolls_the_truck_over(make, roads):
    # 80 km/h into R 60 m (0.84 g asked, wheel lift near 0.42 g) on a high-grip, unbanked,
    # 5 m lane: the whole inner side lifts before the truck runs off the lane
    spec = roads.circle(60.0, 30.0, adhesion=1.2, lane_width=5.0, superelevation=0.0)
    env = make(CustomRoadEnv, spec, initial_speed_range=(80.0, 80.0))
    obs, reward, info, _ = _drive(env, [0.0, -1.0], 200)
    assert info["termination"] == "rollover"
    assert info["metrics"]["max_ltr"] == 1.0 and abs(obs[27]) == 1.0
    assert reward < -0.9 * FAILURE


def test_a_curve_on_ice_ends_in_lane_departure(make, roads):
    env = make(
        CustomRoadEnv, roads.circle(100.0, 40.0, adhesion="ice"), initial_speed_range=(60.0, 60.0)
    )
    obs, _, info, _ = _drive(env, [0.3, -1.0], 200)
    assert info["termination"] == "lane_departure"
    assert abs(obs[29]) > 0.5 * 3.75  # [m] tandem past the lane line
    assert info["reward_terms"]["safety_failure"] == -FAILURE


def test_braking_down_8_percent_on_hot_brakes_ends_in_brake_failure(make, roads):
    env = make(
        CustomRoadEnv,
        roads.straight(1500.0, road_class=None, slope=0.08),
        initial_speed_range=(50.0, 50.0),
        brake_temperature_range=(440.0, 440.0),
    )
    _, _, info, n = _drive(env, [-0.3, -1.0], 300)
    assert info["termination"] == "brake_failure"
    assert info["metrics"]["max_brake_temperature"] > 455.0  # [C] assets/vehicle/brakes.toml
    assert n > 5  # it took braking to get there, not the initial state
    assert info["reward_terms"]["safety_brake"] < 0.0


def test_reaching_the_end_is_a_success(make, roads):
    env = make(CustomRoadEnv, roads.straight(200.0), initial_speed_range=(60.0, 60.0))
    obs, reward, info, _ = _drive(env, [0.5, -1.0], 200)
    assert info["termination"] == "end"
    assert obs[32] <= episode_params().end_margin
    assert info["reward_terms"]["safety_failure"] == 0.0 and reward > 0.0
    m = info["metrics"]
    assert m["mean_downhill_speed"] is None  # a level road has no descent
    assert m["comfort_label"] in (
        "not uncomfortable",
        "a little uncomfortable",
        "fairly uncomfortable",
        "uncomfortable",
    )
    for key in ("a_w", "a_v", "max_ltr", "max_sideslip", "max_brake_temperature"):
        assert key in m


def test_non_finite_physics_ends_the_episode_as_numerical(make):
    """The env's guard (not the physics): a vehicle record with a NaN speed must end the episode
    with "numerical", a finite reward and the last valid observation, inside the Box."""
    env = make(LongDownhillEnv)
    last, _ = env.reset(seed=0)
    real = env.vehicle.step

    def broken(controls):
        s = real(controls)
        s.speed = float("nan")
        return s

    env.vehicle.step = broken
    obs, reward, term, trunc, info = env.step(np.zeros(2, dtype=np.float32))
    assert term and not trunc and info["termination"] == "numerical"
    assert np.isfinite(reward) and reward == -FAILURE
    assert obs.tobytes() == last.tobytes() and obs in env.observation_space


@pytest.mark.slow
def test_full_throttle_down_the_paper_road_ends_in_runaway_or_brake_failure(make):
    env = make(LongDownhillEnv, slope=0.06, initial_speed_range=(60.0, 60.0))
    _, _, info, _ = _drive(env, [1.0, -1.0], 4000)
    assert info["termination"] in ("runaway", "brake_failure")
    assert info["metrics"]["mean_downhill_speed"] > 60.0 / 3.6
