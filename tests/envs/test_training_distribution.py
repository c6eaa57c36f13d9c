"""The per-episode training distribution of one env: LongDownhill's ``height_difference_range``
(a drop drawn every episode) and ``emergency_stop_probability`` (the stop at the bottom in a
share of the episodes); both drawn from ``np_random`` after every existing draw."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from truckgym.envs.downhill import CustomRoadEnv, LongDownhillEnv
from truckgym.envs.scenario import LongDownhill, ScenarioParams


def _descent(spec):
    (down,) = [g for g in spec.vertical if g.grade < 0.0]
    return down


# ------------------------------------------------------------------------- height difference
def test_the_drawn_height_difference_sets_the_length_per_episode():
    p = ScenarioParams(slope_range=(0.03, 0.10), roughness_classes=("A", "B", "C"))
    src = LongDownhill(p, height_difference_range=(150.0, 600.0))
    rng = np.random.default_rng(3)
    drops, slopes = [], []
    for _ in range(200):
        down = _descent(src.draw(rng))
        slopes.append(-down.grade)
        drops.append(-down.grade * down.length)
        assert 500.0 <= down.length <= 20000.0
    assert 150.0 <= min(drops) < 170.0 and 580.0 < max(drops) <= 600.0
    assert 0.03 <= min(slopes) < 0.035 and 0.095 < max(slopes) <= 0.10
    # the same generator, the same draws
    again = np.random.default_rng(3)
    assert [_descent(src.draw(again)).length for _ in range(5)] == [
        d / s for d, s in zip(drops[:5], slopes[:5], strict=True)
    ]


def test_the_drop_is_drawn_after_the_surface():
    """The surface draws (slope, roughness class, adhesion) do not change with the option:
    the drop is one more uniform number after them."""
    p = ScenarioParams(slope_range=(0.03, 0.10), adhesion_choices=("dry_asphalt", "wet_asphalt"))
    fixed = LongDownhill(p, height_difference=300.0)
    drawn = LongDownhill(p, height_difference_range=(300.0, 300.0))
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    for _ in range(5):
        x, y = fixed.draw(a), drawn.draw(b)
        assert x == y  # the same slope, roughness, adhesion and (300 m) drop
        a.uniform()  # the drop's draw (fixed draws none): the streams stay in step
    # a fixed scenario with the range is no longer the reused fixed road
    src = LongDownhill(ScenarioParams(slope=0.05), height_difference_range=(150.0, 600.0))
    rng = np.random.default_rng(0)
    assert len({_descent(src.draw(rng)).length for _ in range(5)}) == 5


def test_the_env_draws_the_drop_deterministically_per_seed(make):
    kw = {"slope_range": (0.03, 0.10), "height_difference_range": (150.0, 600.0)}
    env, twin = make(LongDownhillEnv, **kw), make(LongDownhillEnv, **kw)
    lengths = []
    for seed in (0, 1, 2):
        _, info = env.reset(seed=seed)
        _, info2 = twin.reset(seed=seed)
        assert info["descent"] == info2["descent"]
        d = info["descent"]
        drop = env.road.elevation(d["start"]) - env.road.elevation(d["end"])
        assert 150.0 <= drop <= 600.0
        lengths.append(d["end"] - d["start"])
    assert len(set(lengths)) == 3
    assert env._ezpickle_kwargs["height_difference_range"] == (150.0, 600.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"height_difference_range": 300.0}, r"height_difference_range must be a \(low, high\)"),
        ({"height_difference_range": (0.0, 300.0)}, r"height_difference_range\[0\] must be in"),
        ({"height_difference_range": (100.0, 5000.0)}, r"height_difference_range\[1\] must be in"),
        ({"height_difference_range": (400.0, 300.0)}, "height_difference_range must have low"),
        (
            {"slope_range": (0.03, 0.10), "height_difference_range": (40.0, 600.0)},
            r"height_difference_range / slope must give descents in \[500, 40000\] m .*"
            r"400-20000 m",
        ),
        (
            {"slope_range": (0.03, 0.10), "height_difference_range": (150.0, 1300.0)},
            r"height_difference_range / slope must give descents in \[500, 40000\] m",
        ),
        (
            {"slope": 0.05, "height_difference_range": (10.0, 300.0)},
            r"height_difference_range / slope .* slopes 0.05-0.05: 200-6000 m",
        ),
        (
            {"height_difference": 300.0, "height_difference_range": (150.0, 600.0)},
            "give height_difference_range or a fixed descent_length / height_difference",
        ),
        (
            {"descent_length": 3000.0, "height_difference_range": (150.0, 600.0)},
            "give height_difference_range or a fixed descent_length",
        ),
    ],
)
def test_bad_height_difference_ranges_raise_naming_the_field(kwargs, message):
    with pytest.raises(ValueError, match=message):
        LongDownhillEnv(**kwargs)


# ------------------------------------------------------------------------- emergency stop
@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan"), "often"])
def test_a_bad_emergency_stop_probability_names_the_field(value):
    with pytest.raises(ValueError, match=r"emergency_stop_probability must (be in \[0, 1\]|be a)"):
        LongDownhillEnv(emergency_stop_probability=value)


def test_the_stop_is_drawn_per_episode_deterministically(make):
    env = make(LongDownhillEnv, emergency_stop_probability=0.3)
    twin = make(LongDownhillEnv, emergency_stop_probability=0.3)
    always = make(LongDownhillEnv, emergency_stop_at="bottom")
    _, info = always.reset(seed=0)
    bottom = always._stop_station
    assert bottom is not None and info["emergency_stop"] is None
    on = []
    for seed in range(20):
        _, info = env.reset(seed=seed)
        twin.reset(seed=seed)
        assert "emergency_stop" in info  # the key is there in every episode
        assert env._stop_station == twin._stop_station in (None, bottom)
        on.append(env._stop_station is not None)
    assert 2 <= sum(on) <= 10  # 6 expected of 20
    for share, expected in ((0.0, None), (1.0, bottom)):
        e = make(LongDownhillEnv, emergency_stop_probability=share)
        for seed in range(3):
            e.reset(seed=seed)
            assert e._stop_station == expected


def test_the_stop_draw_comes_after_every_other_draw(make):
    """With probability 1 the episodes are those of ``emergency_stop_at="bottom"`` bit for bit,
    vehicles and payloads drawn as well: the stop's draw is the reset's last."""
    kw = {
        "vehicle_choices": ("rigid_6x4_exhaust", "rigid_6x4_retarder"),
        "payload_range": (0.5, 1.3),
        "slope_range": (0.03, 0.10),
        "height_difference_range": (150.0, 600.0),
    }
    a = make(gym.make, "truckgym/LongDownhill-v1", emergency_stop_probability=1.0, **kw)
    b = make(gym.make, "truckgym/LongDownhill-v1", emergency_stop_at="bottom", **kw)
    for seed in (0, 1):
        oa, ia = a.reset(seed=seed)
        ob, ib = b.reset(seed=seed)
        assert np.array_equal(oa, ob) and ia["descent"] == ib["descent"]
        assert ia["vehicle"]["name"] == ib["vehicle"]["name"]
        act = np.array([0.0, 0.0, 0.0], np.float32)
        for _ in range(3):
            assert np.array_equal(a.step(act)[0], b.step(act)[0])


def test_drawn_episodes_run_the_stop_and_the_others_reach_the_end(make, roads):
    spec = roads.straight(400.0, road_class=None, slope=0.06)
    env = make(
        CustomRoadEnv,
        spec,
        initial_speed_range=(50, 50),
        anti_lock=True,
        action_mode="target_speed",
        emergency_stop_probability=0.5,
    )
    seen = {}
    for seed in range(10):
        env.reset(seed=seed)
        seen.setdefault(env._stop_station is not None, seed)
        if len(seen) == 2:
            break
    assert set(seen) == {True, False}
    for on, seed in seen.items():
        _, info = env.reset(seed=seed)
        assert info["emergency_stop"] is None
        term = False
        while not term:
            _, _, term, _, info = env.step(np.array([-0.2], np.float32))  # 50 km/h
        assert info["termination"] == ("emergency_stop" if on else "end")
        assert (info["emergency_stop"] is not None) is on
        if on:
            assert info["emergency_stop"]["outcome"] == "stopped"
