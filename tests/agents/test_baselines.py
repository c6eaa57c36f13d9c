"""The long-descent baselines (``cruise_jtg``, ``gsrs``, ``model``) on a LongDownhill-v1
observation, in both speed action modes; the oracle's search; the suites' subsets."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import truckgym  # noqa: F401 - registers the ids
from truckgym.agents import oracle
from truckgym.agents.baselines import CruiseJTG, GSRSRule, ModelRule
from truckgym.agents.controllers import make_controller
from truckgym.agents.suites import load_suite, select
from truckgym.envs.observation import feature_index
from truckgym.envs.spec import descent_action, target_speed
from truckgym.eval.gsrs_table import weight_specific_speeds

#: a short LongDownhill-v1 road: 500 m of 8 % (and the paper road's 1720 m besides)
SHORT = {"slope": 0.08, "descent_length": 500.0, "max_episode_steps": 40}


@pytest.fixture(scope="module")
def envs():
    made = {
        m: gym.make("truckgym/LongDownhill-v1", action_mode=m, **SHORT)
        for m in ("target_speed", "descent")
    }
    yield made
    for e in made.values():
        e.close()


def _kmh(action) -> float:
    a = np.asarray(action, dtype=np.float64)
    return 3.6 * (target_speed(a[0]) if a.shape == (1,) else descent_action(a).target)


@pytest.mark.parametrize("name", ["cruise_jtg", "gsrs", "model"])
@pytest.mark.parametrize("mode", ["target_speed", "descent"])
def test_the_baselines_act_on_a_descent_observation(envs, name, mode):
    c = make_controller(name if mode == "target_speed" else f"{name}:mode=descent")
    assert c.action_mode == mode
    env = envs[mode]
    assert env.observation_space.shape == (43,)
    c.check_spaces(env.observation_space, env.action_space)
    obs, info = env.reset(seed=2)
    c.reset(2)
    speeds = []
    for _ in range(20):
        a = c.act(obs, info)
        assert a.dtype == np.float32 and env.action_space.contains(a), (name, mode, a)
        speeds.append(_kmh(a))
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
    assert all(10.0 <= v <= 80.0 + 1e-3 for v in speeds)
    other = envs["descent" if mode == "target_speed" else "target_speed"]
    with pytest.raises(ValueError, match="mode"):
        c.check_spaces(other.observation_space, other.action_space)


def test_the_descent_modes_drive_alike(envs):
    a, b = CruiseJTG(), CruiseJTG(mode="descent")
    info = {"descent": {"start": 1000.0, "end": 1500.0, "grade": -0.06}, "station": 20.0}
    obs = np.zeros(43)
    assert _kmh(a.act(obs, info)) == pytest.approx(_kmh(b.act(obs, info)), abs=1e-4)
    assert descent_action(b.act(obs, info)).gear == "auto"
    with pytest.raises(ValueError, match="mode must be one of"):
        GSRSRule(mode="pedal")


@pytest.mark.parametrize(("grade", "kmh"), [(-0.03, 80.0), (-0.06, 60.0), (-0.10, 20.0)])
def test_cruise_jtg_holds_the_design_speed_of_the_descent(grade, kmh):
    c = CruiseJTG()
    info = {"descent": {"start": 500.0, "end": 3000.0, "grade": grade}, "station": 20.0}
    for station in (20.0, 1000.0, 3500.0):  # before, on and after: one constant speed
        assert _kmh(c.act(np.zeros(43), {**info, "station": station})) == pytest.approx(
            kmh, abs=1e-4
        )
    c.reset()
    assert _kmh(c.act(np.zeros(36), {})) == pytest.approx(80.0, abs=1e-4)  # no descent


def test_the_descent_observation_gives_the_tangent_grade():
    # info's mean grade from start to end includes the vertical curves: 6.8 % for 8 % x 500 m
    info = {"descent": {"start": 1420.0, "end": 1920.0, "grade": -0.068}, "station": 20.0}
    obs = np.zeros(43)
    obs[feature_index("descent_grade")] = -0.08
    obs[feature_index("descent_length")] = 500.0
    c = CruiseJTG()
    c.act(obs, info)
    assert c.speed == 30.0  # the 8 % class
    c.reset()
    c.act(np.zeros(36), info)
    assert c.speed == 40.0  # no preview: info's 6.8 %
    obs[feature_index("descent_length")] = 800.0  # another stretch: not this descent's grade
    c.reset()
    c.act(obs, info)
    assert c.speed == 40.0


def test_gsrs_is_the_weight_specific_speed_of_the_episode():
    mass, length = 40_000.0, 8000.0  # [kg], [m]
    table = weight_specific_speeds(
        [(0.07, length / 1609.344)],
        max_weight_lb=mass / 0.45359237,
        min_weight_lb=mass / 0.45359237,
    )
    want = table.rows[0].max_speed_mph * 1.609344
    assert GSRSRule.gsrs_speed(0.07, length, mass) == pytest.approx(want)
    assert GSRSRule.gsrs_speed(0.09, length, mass) <= want  # steeper: no faster
    assert GSRSRule.gsrs_speed(0.07, length, 60_000.0) <= want  # heavier: no faster
    g = GSRSRule()
    info = {
        "descent": {"start": 1000.0, "end": 1000.0 + length, "grade": -0.07},
        "station": 1000.0,
        "vehicle": {"gross_mass": mass},
    }
    v = _kmh(g.act(np.zeros(43), info))
    assert v == pytest.approx(min(max(want, 10.0), 80.0), abs=0.01)
    assert g.speed == pytest.approx(min(max(want, 10.0), 80.0))
    after = _kmh(g.act(np.zeros(43), {**info, "station": 1000.0 + length + 1.0}))
    assert after == pytest.approx(80.0, abs=1e-3)


def test_model_is_vehicle_aware():
    from truckgym.envs.vehicle.config import VehicleConfig

    light = VehicleConfig.coerce("rigid_6x4_exhaust", 0.3)
    heavy = VehicleConfig.coerce("rigid_6x4_exhaust", 1.3)
    speeds = []
    for cfg in (light, heavy):
        m = ModelRule(max_speed=100.0)
        m._use_vehicle(cfg)
        speeds.append(m.safe_speed(0.08, 6000.0, 40.0))
    assert speeds[1] < speeds[0]


def test_the_oracle_search():
    s = oracle.parse("oracle")
    assert s == oracle.OracleSearch() and s.grid() == [20.0, 40.0, 60.0, 80.0, 100.0]
    assert s.episodes() == 7
    returns = {v: -((v - 47.0) ** 2) for v in s.grid()}
    assert s.around(returns, 1) == [30.0, 50.0]
    returns.update({v: -((v - 47.0) ** 2) for v in s.around(returns, 1)})
    assert oracle.best(returns) == (50.0, -9.0)
    assert oracle.best({30.0: 1.0, 20.0: 1.0}) == (20.0, 1.0)  # ties: the lower speed
    assert oracle.parse("oracle:step=10:refine=2").grid()[:3] == [20.0, 30.0, 40.0]
    assert oracle.parse("cruise:60") is None
    with pytest.raises(ValueError, match="oracle takes"):
        oracle.parse("oracle:speed=3")
    with pytest.raises(ValueError, match="lo and hi"):
        oracle.parse("oracle:lo=50:hi=40")
    # the gear of the search: its constant speeds are cruise (auto) or cruise_low (low)
    assert s.gear == "auto" and s.spec(60.0) == "cruise:60" == oracle.cruise_spec(60.0)
    low = oracle.parse("oracle:gear=low:refine=0")
    assert low.gear == "low" and low.spec(45.0) == "cruise_low:45" and low.episodes() == 5
    with pytest.raises(ValueError, match=r"gear must be one of \('auto', 'low'\), got 'high'"):
        oracle.parse("oracle:gear=high")


def test_suite_subsets_keep_their_seeds():
    full = load_suite("long_downgrade_heldout")
    assert len(full) == 78 and load_suite("long_downgrade") == full
    assert sorted({s.group for s in full}) == [0, 1, 2]
    three = select(full, count=3)
    assert [s.index for s in three] == [0, 26, 52]
    assert three[1] == full[26]
    stops = select(full, groups="2")
    assert len(stops) == 24 and all(s.kwargs["emergency_stop_at"] == "bottom" for s in stops)
    assert [s.index for s in select(full, ids="0,5-7")] == [0, 5, 6, 7]
    assert [s.index for s in select(full, groups=[1], count=2)] == [36, 45]
    with pytest.raises(ValueError, match="scenario ids"):
        select(full, ids="200")
    with pytest.raises(ValueError, match="groups"):
        select(full, groups="7")
