"""The Controller protocol, the baselines, the plug-in specs and bad input."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import truckgym  # noqa: F401 - registers the ids
from truckgym.agents import controllers as ctl
from truckgym.agents.controllers import (
    Controller,
    JTGParams,
    JTGRule,
    ModelRule,
    braking_curve,
    make_controller,
    target_action,
)
from truckgym.envs.observation import N_FEATURES

SPECS = (
    "cruise:60",
    "cruise_pedal:50",
    "jtg",
    "cruise_jtg",
    "gsrs",
    "model",
    "truckgym.agents.controllers:Cruise:45",
)


@pytest.fixture(scope="module")
def envs():
    made = {
        m: gym.make(
            "truckgym/RandomHighway-v0", action_mode=m, max_episode_steps=30, roughness_class="C"
        )
        for m in ("pedal", "target_speed")
    }
    yield made
    for e in made.values():
        e.close()


@pytest.mark.parametrize("spec", SPECS)
def test_controllers_respect_the_action_space(spec, envs):
    c = make_controller(spec)
    assert isinstance(c, Controller) and c.action_mode in ("pedal", "target_speed")
    env = envs[c.action_mode]
    obs, info = env.reset(seed=1)
    c.reset(1)
    for _ in range(30):
        a = c.act(obs, info)
        assert a.dtype == np.float32 and env.action_space.contains(a), (spec, a)
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            break


def test_cruise_is_a_constant_target_and_the_pedal_pi_tracks_it(envs):
    c = make_controller("cruise:60")
    assert c.act(np.zeros(N_FEATURES), {}) == pytest.approx(target_action(60.0))
    assert target_action(60.0)[0] == pytest.approx(0.0)  # 10 + 50 (a + 1) km/h
    assert target_action(200.0)[0] == 1.0 and target_action(0.0)[0] == -1.0
    env = envs["pedal"]
    p = make_controller("cruise_pedal:50")
    obs, info = env.reset(seed=3)
    p.reset()
    for _ in range(30):
        obs, *_, info = env.step(p.act(obs, info))
    assert abs(obs[0] * 3.6 - 50.0) < abs(info["metrics"]["max_speed"] * 3.6 - 50.0) + 6.0


def test_cruise_low_holds_the_down_request_at_the_cruise_target():
    from truckgym.envs.spec import descent_action

    c = make_controller("cruise_low:60")
    assert c.action_mode == "descent" and c.name == "cruise_low:60"
    a = c.act(np.zeros(N_FEATURES), {})
    assert a.dtype == np.float32 and a.shape == (3,)
    d = descent_action(a)
    # the same target as cruise:60, the lever's floor off, the gear request "down"
    assert d.target * 3.6 == pytest.approx(60.0, abs=1e-4)
    assert d.lever == 0.0 and d.gear == "down"
    with pytest.raises(ValueError, match="speed"):
        make_controller("cruise_low:500")


def test_jtg_design_speeds_follow_the_tables():
    j = JTGRule()
    assert j.params == JTGParams.from_asset()
    assert j.design_speed(-0.06, 0.0) == 60.0  # 6 % max grade -> 60 km/h class
    assert j.design_speed(-0.0583, 0.0) == 60.0
    assert j.design_speed(0.07, 0.0) == 40.0  # uphill: the same table
    assert j.design_speed(-0.10, 0.0) == 20.0  # beyond 9 %: the slowest class
    assert j.design_speed(-0.01, 0.0) == 80.0  # capped by max_speed (80 km/h)
    assert j.design_speed(0.0, 1 / 250.0) == 60.0  # general radius 200 <= 250 < 400
    assert j.design_speed(0.0, -1 / 500.0) == 80.0
    assert JTGRule(general_radius=False).design_speed(0.0, 1 / 130.0) == 60.0  # limit 125 m
    obs = np.zeros(N_FEATURES)
    obs[3:9] = [0.0, 0.0, 0.0, 0.0, 0.0, -0.08]  # an 8 % descent 400 m ahead
    v = 10.0 + 50.0 * (j.act(obs, {})[0] + 1.0)
    assert v == pytest.approx(braking_curve([30.0], [400.0], 0.5), abs=1e-3)
    assert 30.0 < v < 80.0


def test_braking_curve():
    assert braking_curve([50.0], [0.0], 0.5) == pytest.approx(50.0)
    v = braking_curve([36.0, 80.0], [100.0, 0.0], 0.5)
    assert v == pytest.approx(3.6 * np.sqrt(10.0**2 + 100.0))


def test_the_model_plans_slower_with_hot_brakes():
    g = ModelRule(retarder=0.0, max_speed=100.0)
    cold = g.safe_speed(0.09, 2000.0, 20.0)
    hot = g.safe_speed(0.09, 2000.0, 200.0)
    assert hot < cold <= 100.0
    assert g.safe_speed(0.09, 2000.0, 300.0) == g.params.min_speed  # already past the limit
    assert g.safe_speed(0.0, 2000.0, 20.0) == g.params.max_speed
    # before the descent: the braking curve to the planned speed at its start
    obs = np.zeros(N_FEATURES)
    obs[21:24] = 20.0
    info = {"descent": {"start": 1000.0, "end": 3000.0, "grade": -0.09}, "station": 500.0}
    g.reset()
    v = 10.0 + 50.0 * (g.act(obs, info)[0] + 1.0)
    assert v == pytest.approx(min(100.0, braking_curve([cold], [500.0], 0.5)), abs=0.01)
    assert g.plans == 1
    g.act(obs, {**info, "station": 550.0})
    assert g.plans == 1  # no replan before the descent
    after = 10.0 + 50.0 * (g.act(obs, {**info, "station": 3100.0})[0] + 1.0)
    assert after == pytest.approx(100.0)


@pytest.mark.parametrize(
    "spec",
    [
        "warp_drive",
        "cruise:fast",
        "",
        "no.such.module:Thing",
        "truckgym.agents.controllers:Nothing",
        "sb3",
    ],
)
def test_unknown_or_bad_controllers_are_named(spec):
    with pytest.raises(ValueError, match=r"controller|CruiseParams|model"):
        make_controller(spec)
    with pytest.raises(ValueError, match="unknown controller 'warp_drive'"):
        make_controller("warp_drive")


def test_a_plugin_that_is_not_a_controller_is_refused():
    with pytest.raises(ValueError, match="does not satisfy the Controller protocol"):
        make_controller("truckgym.agents.controllers:braking_curve:[1]:[1]:1")


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match=r"CruiseParams.speed must be in \[10, 110\]"):
        ctl.Cruise(200.0)
    with pytest.raises(ValueError, match=r"ModelParams\.retarder must be in"):
        ModelRule(retarder=2.0)
    with pytest.raises(ValueError, match=r"JTGParams\.min_speed must be <= max_speed"):
        JTGRule(min_speed=90.0)
    with pytest.raises(ValueError, match="obs must be the 36-feature observation"):
        JTGRule().act(np.zeros(3), {})


def test_the_controllers_read_the_observation_by_feature_name():
    from truckgym.agents import controllers as c
    from truckgym.envs.observation import FEATURE_NAMES

    assert FEATURE_NAMES[c.OBS_SPEED] == "speed" and FEATURE_NAMES[c.OBS_GRADE_HERE] == "grade"
    assert FEATURE_NAMES[c.OBS_GRADE] == ("grade", *(f"grade_{d:g}m" for d in c.PREVIEW[1:]))
    assert FEATURE_NAMES[c.OBS_CURVATURE][0] == "curvature" and len(c.PREVIEW) == 6
    assert all(n.startswith("brake_temperature_") for n in FEATURE_NAMES[c.OBS_BRAKE_T])
