"""Scenario sources: the road specification and the initial state drawn from one generator."""

from __future__ import annotations

import numpy as np
import pytest

from truckgym.envs.downhill import LongDownhillEnv
from truckgym.envs.roads import Road, paper_road
from truckgym.envs.scenario import (
    FixedRoad,
    LongDownhill,
    RandomHighway,
    ScenarioParams,
    adhesion,
    descent_info,
    draw_initial_state,
    road_seed_option,
    roughness_class,
)
from truckgym.envs.validation import rates


def test_long_downhill_uses_the_arguments_and_is_fixed_without_ranges():
    src = LongDownhill(ScenarioParams(slope=0.08, roughness_class="C", adhesion="wet_asphalt"))
    a, b = src.draw(np.random.default_rng(0)), src.draw(np.random.default_rng(1))
    assert a is b  # nothing drawn: the same spec, so the road is reused
    assert min(g.grade for g in a.vertical) == -0.08
    assert a.roughness.road_class == "C" and a.surface == "wet_asphalt"


def test_the_descent_length_is_an_argument(make):
    p = ScenarioParams(slope=0.08)
    paper = LongDownhill(p).draw(np.random.default_rng(0))
    long = LongDownhill(p, descent_length=12000.0).draw(np.random.default_rng(0))
    down = [g for g in long.vertical if g.grade < 0.0]
    assert [g.length for g in down] == [12000.0] and long.length == paper.length + 10000.0
    assert [g.length for g in paper.vertical if g.grade < 0.0] == [2000.0]  # the paper's
    env = make(LongDownhillEnv, slope=0.08, descent_length=12000.0)
    _, info = env.reset(seed=0)
    d = info["descent"]  # what a brake-aware controller plans with
    assert d["end"] - d["start"] == 12000.0 and d["grade"] == pytest.approx(-0.08, abs=5e-3)
    assert env.road.length == long.length


def test_ranges_and_choices_are_drawn_uniformly_from_the_generator():
    p = ScenarioParams(
        slope_range=(0.02, 0.10),
        roughness_classes=("A", "C"),
        adhesion_choices=("dry_asphalt", 0.5),
    )
    src = LongDownhill(p)
    rng = np.random.default_rng(0)
    specs = [src.draw(rng) for _ in range(40)]
    slopes = [-min(g.grade for g in s.vertical) for s in specs]
    assert min(slopes) >= 0.02 and max(slopes) <= 0.10 and np.std(slopes) > 0.01
    assert {s.roughness.road_class for s in specs} == {"A", "C"}
    assert {s.surface for s in specs} == {"dry_asphalt", 0.5}
    rng = np.random.default_rng(0)
    assert [LongDownhill(p).draw(rng) for _ in range(3)] == specs[:3]  # the generator's only


def test_random_highway_is_new_every_episode_and_slope_caps_its_grades():
    rng = np.random.default_rng(3)
    free = RandomHighway(ScenarioParams(slope=None))
    a, b = free.draw(rng), free.draw(rng)
    assert a != b
    capped = RandomHighway(ScenarioParams(slope=0.02)).draw(np.random.default_rng(3))
    assert max(abs(g.grade) for g in capped.vertical) <= 0.02
    assert max(abs(g.grade) for g in a.vertical) > 0.02  # the cap did something
    assert capped.horizontal == a.horizontal  # only the grades change


def test_fixed_road_and_initial_state():
    spec = LongDownhill(ScenarioParams()).draw(np.random.default_rng(0))
    assert FixedRoad(spec).draw(np.random.default_rng(5)) is spec
    p = ScenarioParams(initial_speed_range=(36.0, 72.0), brake_temperature_range=(100.0, 200.0))
    rng = np.random.default_rng(0)
    draws = [draw_initial_state(p, rng) for _ in range(50)]
    assert all(10.0 <= v <= 20.0 and 100.0 <= t <= 200.0 for v, t in draws)  # [m/s], [C]
    assert draw_initial_state(ScenarioParams(), rng)[1] is None  # ambient


def test_the_reset_option_and_the_descent_info():
    assert road_seed_option(None) is None and road_seed_option({}) is None
    assert road_seed_option({"road_seed": np.int64(7)}) == 7
    with pytest.raises(ValueError, match="options takes only 'road_seed'"):
        road_seed_option({"road_seed": 1, "slope": 0.1})
    road = Road.build(paper_road(slope=0.06, road_class=None), np.random.default_rng(0))
    d = descent_info(road)
    assert d["start"] < d["end"] and d["grade"] == pytest.approx(-0.06, rel=0.05)


def test_the_validators_the_evaluator_shares_name_the_argument():
    assert roughness_class("c", None) is None and roughness_class("c", "D") == "D"
    with pytest.raises(ValueError, match="classes must be one of A"):
        roughness_class("classes", "b")  # the env's exact form; the CLI's forms: eval.sweep
    assert adhesion("a", 0.5) == 0.5 and adhesion("a", "ice") == "ice"
    with pytest.raises(ValueError, match="surface"):
        adhesion("surface", "lava")
    assert rates(10.0, 240.0) == (10.0, 240.0, 24)
    with pytest.raises(ValueError, match="control_hz must divide physics_hz = 240 Hz"):
        rates(7.0, 240.0)
    with pytest.raises(ValueError, match="physics_hz must be in"):
        rates(10.0, 20.0)
