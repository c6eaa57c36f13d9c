"""The observation: documented, bounded without clipping, and always inside its Box."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from truckgym.envs.downhill import LongDownhillEnv, RandomHighwayEnv
from truckgym.envs.observation import (
    FEATURE_NAMES,
    PREVIEW_DISTANCES,
    Observation,
    ObservationBuilder,
    RoadTables,
    brake_names,
    feature_index,
    feature_slice,
    preview_names,
)
from truckgym.envs.roads import Road, paper_road, random_highway
from truckgym.envs.roads.roughness import roughness_class, spectrum_constants

DOCS = Path(__file__).resolve().parents[2] / "docs" / "envs.md"


def test_layout_is_documented_feature_by_feature():
    obs = Observation(12)
    assert len(obs.names) == len(set(obs.names)) == obs.space.shape[0] == 36
    # the "descent" set appends to the standard one: one table documents both
    ext = Observation(12, "descent")
    assert ext.names[:36] == obs.names and len(set(ext.names)) == ext.space.shape[0] == 43
    rows = re.findall(r"^\| (\d+) \| `(\w+)` \| ([^|]+) \|", DOCS.read_text(), flags=re.M)
    documented = [(int(i), name, unit.strip()) for i, name, unit in rows]
    assert documented == [(i, f.name, f.unit) for i, f in enumerate(ext.features)]


@pytest.mark.parametrize("observation", ["standard", "descent"])
def test_soft_limits_are_identity_inside_monotone_outside_and_never_leave_the_box(observation):
    obs = Observation(12, observation)
    soft = [i for i, f in enumerate(obs.features) if f.soft]
    assert soft  # speed, accelerations, temperatures, powers, offsets, comfort, distance
    base = np.array([min(max(0.0, f.linear_low), f.linear_high) for f in obs.features])
    for i in soft:
        f = obs.features[i]
        # the soft sides only: a side whose bound is its linear end is bounded by construction
        lo = f.linear_low - 1e6 if f.low < f.linear_low else f.linear_low
        hi = f.linear_high + 1e6 if f.high > f.linear_high else f.linear_high
        xs = np.concatenate([np.linspace(lo, hi, 2001), [f.linear_low, f.linear_high]])
        if f.low < f.linear_low:
            xs = np.append(xs, -1e300)
        if f.high > f.linear_high:
            xs = np.append(xs, 1e300)
        ys = []
        for x in np.sort(xs):
            obs.raw[:] = base
            obs.raw[i] = x
            y = obs.build()
            assert y is not None and y in obs.space
            ys.append(float(y[i]))
            if f.linear_low <= x <= f.linear_high:
                assert y[i] == np.float32(x)  # identity over normal driving
        assert np.all(np.diff(ys) >= 0.0)  # monotone (float32 ties allowed)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_or_impossible_values_are_not_observations(bad):
    obs = Observation(12)
    obs.raw[:] = [max(f.low, min(0.0, f.high)) for f in obs.features]
    assert obs.build() in obs.space
    obs.raw[0] = bad
    assert obs.build() is None
    obs.raw[0] = 0.0
    obs.raw[obs.index["ltr"]] = 1.5  # bounded by construction: a violation is not mapped
    assert obs.build() is None


def test_road_tables_match_the_road_queries():
    for road in (
        Road.build(paper_road(0.06, "B"), np.random.default_rng(0)),
        Road.build(random_highway(np.random.default_rng(3)), np.random.default_rng(4)),
    ):
        tables = RoadTables(road, road.spec.cross_section.lane_centre)
        s = np.random.default_rng(1).uniform(0.0, road.length, 200)
        out = np.zeros(21)
        for si in s:
            tables.preview(si, out, slice(3, 9), slice(9, 15), slice(16, 21))
            grade, curvature = road.preview(si, np.array([0.0, *PREVIEW_DISTANCES]))
            # [-] linear interpolation is exact except within a sample of a vertical curve's end,
            # where it is off by at most 1 m / (4 R_v) (sag radius 3000 m at 80 km/h)
            assert np.allclose(out[3:9], grade, atol=1.0 / (4 * 3000.0))
            assert np.allclose(out[9:15], curvature, atol=1e-5)  # [1/m] one sample of a jump
            assert tables.grade_at(si) == pytest.approx(float(road.grade(si)), abs=2e-5)


@pytest.mark.parametrize("road_class", ["A", "C", "E"])
def test_the_roughness_preview_is_the_iso_8608_slope_rms(road_class):
    """Closed form: the profile's displacement PSD Gd(n0) (n / n0)^-2 makes its slope PSD flat,
    and the slope taken over the sample step dx sees each frequency through
    (2 sin(pi n dx) / dx)^2, so sigma^2 = int Gd(n) (2 sin(pi n dx) / dx)^2 dn over the band.
    The synthesis sets each line's amplitude from Gd exactly, so only the random phases (and the
    two tracks' coherence) scatter a 3.7 km road's value: 3 % covers it."""
    road = Road.build(paper_road(0.06, road_class), np.random.default_rng(7))
    tables = RoadTables(road, road.spec.cross_section.lane_centre)
    c = spectrum_constants()
    n = np.linspace(c["n_min"], c["n_max"], 20001)
    dx = road.dx
    gd = roughness_class(road_class).gd_n0 * (n / c["n0"]) ** -2.0
    sigma = 1000.0 * np.sqrt(np.trapezoid(gd * (2.0 * np.sin(np.pi * n * dx) / dx) ** 2, n))
    whole = tables.roughness_ahead(0.0, window=road.length)
    assert whole == pytest.approx(sigma, rel=0.03)
    # 100 m windows scatter more, but stay far from the next class (a factor of 2)
    windows = [tables.roughness_ahead(s) for s in np.arange(0.0, road.length, 100.0)]
    assert 0.8 * sigma < min(windows) and max(windows) < 1.25 * sigma
    # the end of the road: the last full window, not a shrinking one
    assert tables.roughness_ahead(road.length) == tables.roughness_ahead(road.length - 100.0)


def test_a_smooth_road_previews_no_roughness(roads):
    road = Road.build(roads.straight(500.0, road_class=None), np.random.default_rng(0))
    tables = RoadTables(road, road.spec.cross_section.lane_centre)
    assert tables.roughness_ahead(0.0) == tables.roughness_ahead(450.0) == 0.0


@pytest.mark.parametrize("factory", [LongDownhillEnv, RandomHighwayEnv])
def test_observations_stay_inside_the_box_over_an_episode(make, factory):
    env = make(factory, roughness_class="D", control_hz=5.0)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    assert obs in env.observation_space
    for _ in range(150):
        obs, reward, term, _, _ = env.step(rng.uniform(-0.3, 1.0, 2).astype(np.float32))
        assert obs.dtype == np.float32 and obs in env.observation_space
        assert np.isfinite(reward)
        if term:
            obs, _ = env.reset()


def test_features_are_found_by_name():
    assert feature_index("speed") == 0 and FEATURE_NAMES[feature_index("gear")] == "gear"
    grade = preview_names("grade")
    assert grade == ("grade", *(f"grade_{d:g}m" for d in PREVIEW_DISTANCES))
    sl = feature_slice(grade)
    assert FEATURE_NAMES[sl] == grade
    assert FEATURE_NAMES[feature_slice(brake_names())] == brake_names()
    with pytest.raises(ValueError, match="no observation feature 'gradient'"):
        feature_index("gradient")
    with pytest.raises(ValueError, match="not consecutive"):
        feature_slice(("speed", "gear"))


def test_the_builder_writes_every_feature_by_name(by_hand):
    road = Road.build(paper_road(slope=0.06, road_class="B"), np.random.default_rng(0))
    tables = RoadTables(road, 0.0)
    obs = Observation(12)
    builder = ObservationBuilder(obs)
    builder.start(tables, road.length, ((0, 1), (2, 3), (4, 5)))
    state = by_hand.state(
        speed=14.0,
        brake_temperature=np.array([50, 60, 70, 90, 80, 75.0]),
        retarder_power=123e3,
        gear=9,
        engine_speed=150.0,
        ltr=-0.2,
        tires={"theta": np.full(6, 0.8)},
    )
    s = by_hand.summary(
        state,
        station=1500.0,
        accel_long=-0.3,
        accel_lat=0.4,
        offset=0.25,
        ltr_axle=np.array([0.1, 0.3, 0.2]),
        pedal=-0.5,
        retarder=0.75,
    )
    y = builder.build(s, 0.4, 0.6)
    assert y is not None
    got = {name: float(y[i]) for i, name in enumerate(obs.names)}
    expect = {
        "speed": 14.0,
        "accel_long": -0.3,
        "accel_lat": 0.4,
        "adhesion": 0.8,
        "brake_temperature_front": 60.0,
        "brake_temperature_middle": 90.0,
        "brake_temperature_rear": 80.0,
        "retarder_power": 123.0,
        "gear": 9.0,
        "engine_speed": 150.0 * 30.0 / np.pi,
        "ltr": -0.2,
        "ltr_axle_max": 0.3,
        "lateral_offset": 0.25,
        "comfort_a_v": 0.4,
        "comfort_a_w_1s": 0.6,
        "distance_to_go": road.length - 1500.0,
        "pedal": -0.5,
        "retarder": 0.75,
        "roughness_100m": tables.roughness_ahead(1500.0),
        "grade": tables.grade_at(1500.0),
    }
    for name, v in expect.items():
        assert got[name] == pytest.approx(v, rel=1e-6), name
    with pytest.raises(ValueError, match="wheel_groups must hold 3 axle groups"):
        builder.start(tables, road.length, ((0, 1), (2, 3)))
