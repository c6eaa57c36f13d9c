"""The reward: weights as data, the sum of its named terms, each term in the right direction."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from truckgym.assets import load_toml
from truckgym.envs.downhill import CustomRoadEnv, LongDownhillEnv
from truckgym.envs.registration import V1_DEFAULTS
from truckgym.envs.reward import TERM_FUNCTIONS, TERMS, RewardWeights, reward_terms, total

#: the episode values the reward reads: running seat a_w [m/s^2], lane-departure offset [m],
#: the brakes' fade limit and failure temperature [C], whether it ended in a failure
EPISODE = {
    "a_w_1s": 0.2,
    "departure_offset": 1.875,
    "brake_limit": 260.0,
    "brake_failure": 455.0,
    "failed": False,
    "brake_limit_passed_now": False,
}


def _terms(by_hand, w, **change):
    """The terms of a hand-built step: ``change`` sets summary fields, the episode's values
    (``a_w_1s``, ``failed``), or the end-of-step ``brake_temperature`` [C] and the
    ``locked_fraction`` of the wheels."""
    episode = {k: change.pop(k) if k in change else v for k, v in EPISODE.items()}
    state = {}
    if "brake_temperature" in change:
        state["brake_temperature"] = np.full(6, change.pop("brake_temperature"))
    if "locked_fraction" in change:
        locked = round(6 * change.pop("locked_fraction"))
        state["tires"] = {"slip_ratio": np.where(np.arange(6) < locked, -1.0, 0.0)}
    if "ltr" in change:
        change["ltr_axle"] = np.array([change.pop("ltr"), 0.0, 0.0])
    if "offset" in change:
        change["offset_max"] = change.pop("offset")
    s = by_hand.summary(by_hand.state(**state), **change)
    return reward_terms(w, s, SimpleNamespace(**episode))


def test_weights_come_from_the_asset_with_units_and_sources():
    w = RewardWeights.from_asset()
    entries = load_toml("envs/reward.toml")["params"]
    # every field but ``extra`` (the weights of terms registered from outside the package)
    assert set(entries) == {f.name for f in dataclasses.fields(RewardWeights)} - {"extra"}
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
        ("comfort", "a_w_1s", 0.9),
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
def test_each_term_gets_worse_in_its_direction(by_hand, term, field, worse):
    w = RewardWeights.from_asset()
    good = _terms(by_hand, w)
    bad = _terms(by_hand, w, **{field: worse})
    assert bad[term] < good[term] <= 0.0
    assert all(bad[t] == good[t] for t in TERMS if t != term)  # and only that term moves


def test_the_brake_limit_is_paid_once_in_the_v1_weights_only(by_hand):
    v0 = RewardWeights.from_asset()
    v1 = RewardWeights.coerce(V1_DEFAULTS["reward_weights"])
    assert v0.brake_limit == 0.0 and v1.brake_limit > 0.0 and v1.brake > v0.brake
    # the two fields -v1 changes
    assert dataclasses.replace(v1, brake_limit=0.0, brake=v0.brake) == v0
    assert _terms(by_hand, v0, brake_limit_passed_now=True)["safety_brake_limit"] == 0.0
    good, bad = _terms(by_hand, v1), _terms(by_hand, v1, brake_limit_passed_now=True)
    assert bad["safety_brake_limit"] == -v1.brake_limit and good["safety_brake_limit"] == 0.0
    assert all(bad[t] == good[t] for t in TERMS if t != "safety_brake_limit")
    # once per event, not per second: the control step's length does not scale it
    assert _terms(by_hand, v1, brake_limit_passed_now=True, dt=0.2)["safety_brake_limit"] == (
        -v1.brake_limit
    )


def test_progress_grows_with_distance_and_every_rate_term_scales_with_dt(by_hand):
    w = RewardWeights.from_asset()
    assert _terms(by_hand, w, distance=3.0)["progress"] > _terms(by_hand, w)["progress"] > 0.0
    bad = {"a_w_1s": 0.9, "ltr": 0.5, "brake_temperature": 300.0, "pedal_rate": 2.0}
    one, two = _terms(by_hand, w, **bad), _terms(by_hand, w, **bad, dt=0.2)
    for t in ("time", "comfort", "safety_ltr", "safety_brake", "smoothness"):
        assert two[t] == pytest.approx(2.0 * one[t])


def test_time_costs_the_same_every_second_whatever_else_happens(by_hand):
    w = RewardWeights.from_asset()
    assert w.time > 0.0
    base = _terms(by_hand, w)["time"]
    assert base == pytest.approx(-w.time * 0.1)
    for field, worse in [
        ("distance", 0.0),
        ("a_w_1s", 0.9),
        ("ltr", 0.6),
        ("failed", True),
        ("brake_temperature", 350.0),
    ]:
        assert _terms(by_hand, w, **{field: worse})["time"] == base
    assert _terms(by_hand, w, dt=0.2)["time"] == pytest.approx(2.0 * base)


def test_a_numerical_step_earns_only_the_failure_penalty(by_hand):
    w = RewardWeights.from_asset()
    terms = _terms(by_hand, w, numerical=True, a_w_1s=3.0, distance=5.0)
    assert tuple(terms) == TERMS and terms["safety_failure"] == -w.failure
    assert all(v == 0.0 for k, v in terms.items() if k != "safety_failure")


def test_a_term_is_one_function_of_the_weights_the_step_and_the_episode(by_hand):
    w = RewardWeights.from_asset()
    s, e = by_hand.summary(), SimpleNamespace(**EPISODE)
    assert tuple(TERM_FUNCTIONS) == TERMS
    assert reward_terms(w, s, e) == {name: f(w, s, e) for name, f in TERM_FUNCTIONS.items()}


@pytest.mark.parametrize("length", [1000.0, 3700.0])
def test_with_the_time_term_a_fixed_road_pays_more_the_faster_it_is_driven(by_hand, length):
    """Closed form: a road of ``length`` driven at constant v in n steps of dt earns
    length / v_ref - w_t length / v from progress and time (nothing else costing); without the
    time term every speed earns the same, so only penalties would rank speeds."""
    w = RewardWeights.from_asset()
    v_ref = w.reference_speed / 3.6  # [m/s]
    dt = 0.1

    def road_return(v: float, weights: RewardWeights) -> float:
        n = round(length / (v * dt))
        step = _terms(
            by_hand,
            weights,
            dt=dt,
            distance=length / n,
            a_w_1s=0.0,
            ltr=0.0,
            sideslip=0.0,
            offset=0.0,
        )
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


def test_v1_pays_the_brake_limit_once_when_the_drums_first_pass_it(make):
    import gymnasium as gym

    from truckgym.envs.spec import descent_action_of

    paid = []
    for start in (250.0, 350.0):  # [C] drums below and above the GSRS limit at the start
        env = make(gym.make, "truckgym/LongDownhill-v1", brake_temperature_range=(start, start))
        env.reset(seed=3)
        terms = [env.step(descent_action_of(50.0))[4]["reward_terms"] for _ in range(4)]
        paid.append([t["safety_brake_limit"] for t in terms])
    w = RewardWeights.coerce(V1_DEFAULTS["reward_weights"])
    assert paid[0] == [0.0] * 4
    assert paid[1] == [-w.brake_limit, 0.0, 0.0, 0.0]  # once, in the first step past 260 C
    v0 = make(LongDownhillEnv, brake_temperature_range=(350.0, 350.0))
    v0.reset(seed=3)
    assert v0.step([0.1, -1.0])[4]["reward_terms"]["safety_brake_limit"] == 0.0


def test_weights_are_arguments(make):
    env = make(
        LongDownhillEnv, roughness_class="D", reward_weights={"comfort": 0.0, "progress": 2.0}
    )
    base = make(LongDownhillEnv, roughness_class="D")
    a = [0.3, -1.0]
    t, b = _mean_terms(env, a, 30, 10), _mean_terms(base, a, 30, 10)
    assert t["comfort"] == 0.0 and b["comfort"] < 0.0
    assert t["progress"] == pytest.approx(2.0 * b["progress"])
