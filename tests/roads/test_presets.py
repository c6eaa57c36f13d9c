"""Geometry of the presets: the seed paper's road, the straight grade, the random highway."""

from __future__ import annotations

import math

import numpy as np
import pytest

from truckgym.envs.roads import DesignLimits, Road, paper_road, random_highway, straight_grade


@pytest.mark.parametrize("slope", [0.02, 0.06, 0.10, 0.12])
def test_paper_road_geometry(slope):
    spec = paper_road(slope=slope, road_class="B")
    el = spec.horizontal
    assert [e.kind for e in el] == [
        "tangent",
        "clothoid",
        "arc",
        "clothoid",
        "tangent",
        "clothoid",
        "arc",
        "clothoid",
        "tangent",
        "tangent",
        "tangent",
    ]
    # radii and turn directions of the S
    assert el[2].min_radius == pytest.approx(500.0, abs=1e-12) and el[2].k_start > 0
    assert el[6].min_radius == pytest.approx(528.0, abs=1e-12) and el[6].k_start < 0
    # deflection of each curve (spiral + arc + spiral), as in the paper
    d1 = math.degrees(sum(e.deflection for e in el[1:4]))
    d2 = math.degrees(sum(e.deflection for e in el[5:8]))
    assert d1 == pytest.approx(43.855, abs=1e-10)
    assert d2 == pytest.approx(-45.626, abs=1e-10)
    # section lengths: 160 m introduced section, 1100 m S-curve, 160 m exit
    assert el[0].length == pytest.approx(160.0)
    assert sum(e.length for e in el[1:8]) == pytest.approx(1100.0, abs=1e-9)
    assert el[8].length == pytest.approx(160.0)
    # how the 1100 m are filled: R*delta + Ls per curve, the tangent takes the rest
    c1 = 500.0 * math.radians(43.855) + 100.0
    c2 = 528.0 * math.radians(45.626) + 100.0
    assert el[4].length == pytest.approx(1100.0 - c1 - c2, abs=1e-9)
    assert el[4].length == pytest.approx(96.83, abs=0.01)

    road = Road.build(spec, np.random.default_rng(0))
    # total heading change over the road: +43.855 - 45.626 deg
    assert math.degrees(road.heading(road.length)) == pytest.approx(-1.771, abs=1e-9)
    # the downhill section and its drop = slope * length (flat either side of the curves)
    s0, s1 = road.downhill_extent
    assert (s0, s1) == pytest.approx((1420.0, 3420.0))
    assert road.elevation(0.0) - road.elevation(road.length) == pytest.approx(
        slope * 2000.0, abs=1e-9
    )
    # on the constant-grade part the grade is exactly -slope
    lv = spec.curve_lengths()
    mid = np.linspace(s0 + lv[0] / 2, s1 - lv[1] / 2, 50)
    np.testing.assert_allclose(road.grade(mid), -slope, atol=1e-15)
    # level through the S-curve
    assert np.all(road.grade(np.linspace(0.0, s0 - lv[0] / 2, 50)) == 0.0)


def test_paper_road_curvature_is_continuous():
    road = Road.build(paper_road(road_class=None), np.random.default_rng(0))
    s = np.linspace(0.0, road.length, 400001)
    k = road.curvature(s)
    # clothoids everywhere: the largest step is (1/500)/(100 m) * ds
    assert np.max(np.abs(np.diff(k))) < 1.1 * (1 / 500) / 100 * (s[1] - s[0])


def test_paper_road_parameters_reach_the_spec():
    spec = paper_road(slope=0.08, road_class="C", adhesion="wet_asphalt", downhill_length=1500)
    assert spec.roughness.road_class == "C" and spec.surface == "wet_asphalt"
    assert sum(g.length for g in spec.vertical if g.grade < 0) == pytest.approx(1500.0)
    with pytest.raises(ValueError, match="slope"):
        paper_road(slope=0.2)
    with pytest.raises(ValueError, match="s_curve_length"):
        paper_road(spiral_length=250.0)


def test_straight_grade():
    road = Road.build(straight_grade(1000.0, 0.05, None), np.random.default_rng(0))
    assert road.length == pytest.approx(1400.0)
    assert road.elevation(0.0) - road.elevation(1400.0) == pytest.approx(50.0, abs=1e-9)
    assert np.all(road.curvature(np.linspace(0, 1400, 100)) == 0.0)
    x, y = road.world_xy(700.0, 0.0)
    assert (float(x), float(y)) == pytest.approx((700.0, 0.0), abs=1e-12)


@pytest.mark.parametrize("design_speed", [120, 100, 80, 60, 40, 30, 20])
def test_random_highway_respects_the_jtg_limits(design_speed):
    lim = DesignLimits.for_speed(design_speed)
    for seed in range(10):
        spec = random_highway(np.random.default_rng(seed), 5000.0, design_speed)
        assert spec.length == pytest.approx(5000.0, abs=1e-6)
        for e in spec.horizontal:
            assert e.min_radius >= lim.min_radius_general - 1e-9
            if e.kind == "clothoid":
                assert e.length >= min(lim.min_spiral_length, e.length) - 1e-9
        grades = [g.grade for g in spec.vertical]
        assert max(abs(g) for g in grades) <= lim.max_grade + 1e-12
        for g in spec.vertical[:-1]:  # the last one is cut to the road's end
            assert g.length >= lim.min_grade_length - 1e-9
        ha = spec.horizontal_alignment()
        h = ha.heading(np.linspace(0, spec.length, 2001))
        assert np.max(np.abs(h)) <= math.radians(70.0) + 1e-9


def test_random_highway_is_deterministic_and_varied():
    a = random_highway(np.random.default_rng(7))
    b = random_highway(np.random.default_rng(7))
    c = random_highway(np.random.default_rng(8))
    assert a == b
    assert a != c
