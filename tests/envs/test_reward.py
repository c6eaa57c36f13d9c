"""The reward: weights as data, the sum of its named terms, each term in the right direction."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from truckgym.assets import load_toml
from truckgym.envs.downhill import CustomRoadEnv, LongDownhillEnv
from truckgym.envs.reward import TERMS, RewardWeights, reward_terms, total

BASE = {"dt": 0.1, "distance": 1.5, "a_w": 0.2, "ltr": 0.1, "sideslip": 0.005, "offset": 0.1,
        "departure_offset": 1.875, "brake_temperature": 100.0, "brake_limit": 260.0,
        "brake_failure": 455.0, "locked_fraction": 0.0, "pedal_rate": 0.0,
        "retarder_rate": 0.0, "failed": False}  # fmt: skip


def test_weights_come_from_the_asset_with_units_and_sources():
    w = RewardWeights.from_asset()
    entries = load_toml("envs/reward.toml")["params"]
    assert set(entries) == {f.name for f in dataclasses.fields(RewardWeights)}
    for entry in entries.values():
        assert entry["unit"] and entry["source"]
    assert RewardWeights.coerce(None) == w
    assert RewardWeights.coerce({"comfort": 0.5}) == dataclasses.replace(w, comfort=0.5)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ({"bogus": 1.0}, r"reward_weights has unknown fields \['bogus'\]"),
        ({"comfort": -1.0}, "comfort must be >= 0"),
        ({"reference_speed": 0.0}, "reference_speed must be > 0"),
        ({"ltr": "high"}, r"reward_weights\['ltr'\] must be a number"),
        ([1.0, 2.0], "reward_weights must be a RewardWeights"),
    ],
)
def test_bad_weights_raise_naming_the_field(value, message):
    with pytest.raises(ValueError, match=message):
        RewardWeights.coerce(value)


@pytest.mark.parametrize(
    ("term", "field", "worse"),
    [
        ("comfort", "a_w", 0.9),
        ("safety_ltr", "ltr", 0.6),
        ("safety_sideslip", "sideslip", 0.05),
        ("safety_lane", "offset", 1.2),
        ("safety_brake", "brake_temperature", 350.0),
        ("safety_wheel_lock", "locked_fraction", 0.5),
        ("smoothness", "pedal_rate", 3.0),
        ("smoothness", "retarder_rate", -3.0),
        ("safety_failure", "failed", True),
    ],
)
def test_each_term_gets_worse_in_its_direction(term, field, worse):
    w = RewardWeights.from_asset()
    good = reward_terms(w, **BASE)
    bad = reward_terms(w, **{**BASE, field: worse})
    assert bad[term] < good[term] <= 0.0
    assert all(bad[t] == good[t] for t in TERMS if t != term)  # and only that term moves


def test_progress_grows_with_distance_and_every_rate_term_scales_with_dt():
    w = RewardWeights.from_asset()
    assert reward_terms(w, **{**BASE, "distance": 3.0})["progress"] > reward_terms(w, **BASE)[
        "progress"
    ] > 0.0
    bad = {**BASE, "a_w": 0.9, "ltr": 0.5, "brake_temperature": 300.0, "pedal_rate": 2.0}
    one, two = reward_terms(w, **bad), reward_terms(w, **{**bad, "dt": 0.2})
    for t in ("time", "comfort", "safety_ltr", "safety_brake", "smoothness"):
        assert two[t] == pytest.approx(2.0 * one[t])


def test_time_costs_the_same_every_second_whatever_else_happens():
    w = RewardWeights.from_asset()
    assert w.time > 0.0
    base = reward_terms(w, **BASE)["time"]
    assert base == pytest.approx(-w.time * BASE["dt"])
    for field, worse in [("distance", 0.0), ("a_w", 0.9), ("ltr", 0.6), ("failed", True),
                         ("brake_temperature", 350.0)]:  # fmt: skip
        assert reward_terms(w, **{**BASE, field: worse})["time"] == base
    assert reward_terms(w, **{**BASE, "dt": 0.2})["time"] == pytest.approx(2.0 * base)


@pytest.mark.parametrize("length", [1000.0, 3700.0])
def test_with_the_time_term_a_fixed_road_pays_more_the_faster_it_is_driven(length):
    """Closed form: a road of ``length`` driven at constant v in n steps of dt earns
    length / v_ref - w_t length / v from progress and time (nothing else costing); without the
    time term every speed earns the same, so only penalties would rank speeds."""
    w = RewardWeights.from_asset()
    v_ref = w.reference_speed / 3.6  # [m/s]
    dt = 0.1

    def road_return(v: float, weights: RewardWeights) -> float:
        n = round(length / (v * dt))
        step = reward_terms(weights, **{**BASE, "dt": dt, "distance": length / n, "a_w": 0.0,
                                        "ltr": 0.0, "sideslip": 0.0, "offset": 0.0})
        return n * (step["progress"] + step["time"])

    speeds = [5.0, 10.0, 20.0, 25.0]  # [m/s]: a whole number of 0.1 s steps over either road
    got = [road_return(v, w) for v in speeds]
    assert got == pytest.approx([length / v_ref - w.time * length / v for v in speeds], rel=1e-12)
    assert got == sorted(got) and got[0] < got[-1]
    flat = [road_return(v, dataclasses.replace(w, time=0.0)) for v in speeds]
    assert flat == pytest.approx([length / v_ref] * len(speeds), rel=1e-12)


def test_the_reward_is_the_sum_of_its_named_terms(make):
    env = make(LongDownhillEnv)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(10):
        _, reward, _, _, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        terms = info["reward_terms"]
        assert tuple(terms) == TERMS
        assert reward == sum(terms.values()) == total(terms)
        assert all(isinstance(v, float) for v in terms.values())


def _mean_terms(env, action, steps, skip, seed=0):
    env.reset(seed=seed)
    rows = []
    for k in range(steps):
        _, _, term, _, info = env.step(np.asarray(action, dtype=np.float32))
        assert not term, info["termination"]
        if k >= skip:
            rows.append(info["reward_terms"])
    return {t: float(np.mean([r[t] for r in rows])) for t in TERMS}


def test_faster_on_a_rough_road_costs_comfort(make, roads):
    spec = roads.straight(900.0, road_class="D")
    slow = make(CustomRoadEnv, spec, action_mode="target_speed", initial_speed_range=(30, 30))
    fast = make(CustomRoadEnv, spec, action_mode="target_speed", initial_speed_range=(80, 80))
    to_action = lambda kmh: [(kmh - 10.0) / 50.0 - 1.0]  # noqa: E731
    c_slow = _mean_terms(slow, to_action(30.0), 60, 20)
    c_fast = _mean_terms(fast, to_action(80.0), 60, 20)
    assert c_fast["comfort"] < c_slow["comfort"] <= 0.0
    assert c_fast["comfort"] < -0.01  # clearly above the 0.315 m/s^2 threshold at 80 km/h
    assert c_fast["progress"] > c_slow["progress"]


def test_a_hot_brake_costs_safety(make):
    cold = make(LongDownhillEnv)
    hot = make(LongDownhillEnv, brake_temperature_range=(350.0, 350.0))
    a = [0.1, -1.0]
    t_cold, t_hot = _mean_terms(cold, a, 5, 0), _mean_terms(hot, a, 5, 0)
    assert t_cold["safety_brake"] == 0.0
    assert t_hot["safety_brake"] < 0.0


def test_weights_are_arguments(make):
    env = make(LongDownhillEnv, roughness_class="D", reward_weights={"comfort": 0.0,
                                                                        "progress": 2.0})
    base = make(LongDownhillEnv, roughness_class="D")
    a = [0.3, -1.0]
    t, b = _mean_terms(env, a, 30, 10), _mean_terms(base, a, 30, 10)
    assert t["comfort"] == 0.0 and b["comfort"] < 0.0
    assert t["progress"] == pytest.approx(2.0 * b["progress"])
