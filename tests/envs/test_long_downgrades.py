"""Long downgrades in the envs: LongDownhill's ``height_difference`` and the JTG downgrade env."""

from __future__ import annotations

import numpy as np
import pytest

from truckgym.envs.downhill import JtgDowngradeEnv, LongDownhillEnv
from truckgym.envs.roads import Road, downgrade_segments, jtg_downgrade_sections, paper_road
from truckgym.envs.scenario import JtgDowngrade, LongDownhill, ScenarioParams


def _descent(spec):
    return [g for g in spec.vertical if g.grade < 0.0]


@pytest.mark.parametrize(
    ("slope", "height"),
    [(0.02, 300.0), (0.05, 300.0), (0.08, 300.0), (0.12, 60.0), (0.0125, 500.0)],
)
def test_height_difference_gives_the_length_and_the_drop(slope, height):
    spec = LongDownhill(ScenarioParams(slope=slope), height_difference=height).draw(
        np.random.default_rng(0)
    )
    (down,) = _descent(spec)
    # length = H / G in floating point (one rounding); the drop grade x length on the grade
    # line, level before and after the descent, so the road drops H to rounding (1e-9 m)
    assert down.length == height / slope and down.grade == -slope
    road = Road.build(spec, np.random.default_rng(0))
    assert road.elevation(0.0) - road.elevation(road.length) == pytest.approx(height, abs=1e-9)
    assert spec == paper_road(slope=slope, road_class="B", downhill_length=height / slope)


def test_height_difference_with_a_slope_range_keeps_the_drop_per_episode():
    src = LongDownhill(ScenarioParams(slope_range=(0.03, 0.09)), height_difference=300.0)
    rng = np.random.default_rng(1)
    for _ in range(10):
        (down,) = _descent(src.draw(rng))
        assert -down.grade * down.length == pytest.approx(300.0, rel=1e-15)
        assert 300.0 / 0.09 <= down.length <= 300.0 / 0.03


def test_without_height_difference_the_paper_road_is_unchanged():
    p = ScenarioParams(slope=0.06)
    spec = LongDownhill(p).draw(np.random.default_rng(0))
    assert LongDownhill(p, height_difference=None).draw(np.random.default_rng(0)) == spec
    assert spec == paper_road(slope=0.06, road_class="B")
    assert [g.length for g in _descent(spec)] == [2000.0]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (
            {"descent_length": 6000.0, "height_difference": 300.0},
            r"give descent_length or height_difference, not both .*descent_length=6000.0 and "
            r"height_difference=300.0",
        ),
        ({"height_difference": 0.0}, r"height_difference must be in \(0, 4800\], got 0.0"),
        ({"height_difference": -10.0}, r"height_difference must be in \(0, 4800\]"),
        ({"height_difference": 5000.0}, r"height_difference must be in \(0, 4800\]"),
        ({"height_difference": float("nan")}, "height_difference must be in"),
        ({"height_difference": "tall"}, "height_difference must be a number"),
        (
            {"height_difference": 10.0},
            r"height_difference / slope = 166.667 m must be in \[500, 40000\] m .*slope=0.06",
        ),
        (
            {"height_difference": 3000.0},
            r"height_difference / slope = 50000 m must be in \[500, 40000\]",
        ),
        (
            {"height_difference": 40.0, "slope_range": (0.02, 0.1)},
            r"height_difference / slope_range\[1\] = 400 m must be in \[500, 40000\]",
        ),
    ],
)
def test_bad_height_differences_raise_naming_the_field(kwargs, message):
    with pytest.raises(ValueError, match=message):
        LongDownhillEnv(**kwargs)


def test_the_env_takes_the_height_difference(make):
    env = make(LongDownhillEnv, slope=0.05, height_difference=300.0)
    _, info = env.reset(seed=0)
    d = info["descent"]
    assert d["end"] - d["start"] == 300.0 / 0.05
    assert env.road.elevation(0.0) - env.road.elevation(env.road.length) == pytest.approx(
        300.0, abs=1e-9
    )
    assert env._ezpickle_kwargs["height_difference"] == 300.0  # what pickling rebuilds


def test_the_jtg_downgrade_source_is_fixed_by_layout_seed_or_new_each_episode():
    p = ScenarioParams(None, "C")
    fixed = JtgDowngrade(p, 0.04, 300.0, 80.0, layout_seed=4)
    a, b = fixed.draw(np.random.default_rng(0)), fixed.draw(np.random.default_rng(1))
    assert a is b  # nothing drawn: the road is reused
    assert downgrade_segments(a) == jtg_downgrade_sections(
        0.04, 300.0, 80.0, np.random.default_rng(4)
    )
    free = JtgDowngrade(p, 0.04, 300.0, 80.0)
    rng = np.random.default_rng(2)
    x, y = free.draw(rng), free.draw(rng)
    assert x.vertical != y.vertical
    assert free.draw(np.random.default_rng(2)) == x  # the generator's only
    with pytest.raises(ValueError, match="layout_seed must be None or an integer >= 0"):
        JtgDowngrade(p, layout_seed=-1)
    with pytest.raises(ValueError, match=r"average_grade 0.05 over .* averages"):
        JtgDowngrade(p, average_grade=0.05)


def test_the_jtg_downgrade_env(make):
    env = make(
        JtgDowngradeEnv,
        average_grade=0.04,
        height_difference=200.0,
        layout_seed=1,
        roughness_class=None,
    )
    _, info = env.reset(seed=0)
    segs = downgrade_segments(env.road.spec)
    assert segs == jtg_downgrade_sections(0.04, 200.0, 80.0, np.random.default_rng(1))
    assert info["descent"]["end"] - info["descent"]["start"] == pytest.approx(5000.0, rel=1e-12)
    assert env.road.elevation(0.0) - env.road.elevation(env.road.length) == pytest.approx(
        200.0, abs=1e-9
    )
    obs, *_ = env.step(np.zeros(2, np.float32))
    assert np.all(np.isfinite(obs))
    with pytest.raises(ValueError, match=r"average_grade must be in \(0, 0.05\]"):
        JtgDowngradeEnv(average_grade=0.08)
    with pytest.raises(ValueError, match=r"unknown argument\(s\) \['slope'\]"):
        JtgDowngradeEnv(slope=0.05)
