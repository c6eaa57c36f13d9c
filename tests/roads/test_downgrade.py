"""JTG-conforming multi-segment long downgrades and their GSRS segments."""

from __future__ import annotations

import math

import numpy as np
import pytest

from truckgym.envs.roads import (
    DesignLimits,
    GradeSection,
    Road,
    RoadSpec,
    downgrade_segments,
    gsrs_segments,
    jtg_downgrade,
    jtg_downgrade_sections,
    paper_road,
    tangent,
)
from truckgym.envs.roads.downgrade import METRES_PER_MILE, downgrade_rules
from truckgym.eval.gsrs import gsrs_profile_temperature, gsrs_segment_temperature

# (design speed km/h, average grade, height difference m): every speed class, gentle to close
# to the steepest sustainable average (80 km/h: 4.56 %), short to 40 km long
CASES = [
    (120, 0.02, 300.0),
    (100, 0.03, 300.0),
    (80, 0.01, 300.0),
    (80, 0.04, 300.0),
    (80, 0.045, 1000.0),
    (60, 0.05, 600.0),
    (40, 0.06, 300.0),
    (30, 0.06, 1000.0),
    (20, 0.07, 300.0),
    (80, 0.03, 40.0),
    (80, 0.04, 1600.0),
]


def _check_jtg(sections, lim: DesignLimits) -> None:
    relief = downgrade_rules().relief_max_grade
    for i, (g, length) in enumerate(sections):
        assert 0.0 < g <= lim.max_grade, (i, g)
        assert lim.min_grade_length <= length <= lim.max_grade_length(g), (i, g, length)
        if g > relief and math.isfinite(lim.max_grade_length(g)):
            # a grade with a maximum length: a relief section on either side (or the road's end)
            for j in (i - 1, i + 1):
                if 0 <= j < len(sections):
                    gj, lj = sections[j]
                    assert gj <= relief and lj >= lim.min_grade_length, (i, j, sections[j])


@pytest.mark.parametrize(("speed", "grade", "height"), CASES)
def test_every_section_is_within_the_jtg_limits(speed, grade, height):
    lim = DesignLimits.for_speed(speed)
    for seed in range(4):
        sections = jtg_downgrade_sections(grade, height, speed, np.random.default_rng(seed))
        assert len(sections) >= 2 or height <= 40.0  # multi-segment unless the descent is short
        _check_jtg(sections, lim)


@pytest.mark.parametrize(("speed", "grade", "height"), CASES)
def test_the_average_grade_and_height_difference_are_as_asked(speed, grade, height):
    # the lengths are solved for both totals, so they hold to rounding (1e-12 relative)
    sections = jtg_downgrade_sections(grade, height, speed, np.random.default_rng(7))
    length = math.fsum(s for _, s in sections)
    drop = math.fsum(g * s for g, s in sections)
    assert length == pytest.approx(height / grade, rel=1e-12)
    assert drop == pytest.approx(height, rel=1e-12)
    assert drop / length == pytest.approx(grade, rel=1e-12)


def test_the_road_drops_the_height_difference_and_round_trips_its_sections():
    rng = np.random.default_rng(3)
    spec = jtg_downgrade(0.04, 300.0, 80.0, rng, road_class=None)
    road = Road.build(spec, rng)
    # outside the vertical curves the road lies on the grade lines and the symmetric parabolas
    # do not change the drop, so level end to level end it is the height difference (rounding)
    assert road.elevation(0.0) - road.elevation(road.length) == pytest.approx(300.0, abs=1e-9)
    segs = downgrade_segments(spec)
    assert segs == jtg_downgrade_sections(0.04, 300.0, 80.0, np.random.default_rng(3))
    s0, s1 = road.downhill_extent
    assert s1 - s0 == pytest.approx(300.0 / 0.04, rel=1e-12)
    assert spec.vertical[0].grade == 0.0 and spec.vertical[-1].grade == 0.0  # level ends
    assert [e.kind for e in spec.horizontal] == ["tangent"]
    # on the middle of each section the grade is the section's (the vertical curves are short)
    pvi = s0 + np.concatenate(([0.0], np.cumsum([s for _, s in segs])))
    np.testing.assert_allclose(
        road.grade(0.5 * (pvi[:-1] + pvi[1:])), [-g for g, _ in segs], atol=1e-15
    )


def test_the_layout_is_a_function_of_the_seed():
    a = jtg_downgrade(0.04, 300.0, 80.0, np.random.default_rng(11))
    b = jtg_downgrade(0.04, 300.0, 80.0, np.random.default_rng(11))
    c = jtg_downgrade(0.04, 300.0, 80.0, np.random.default_rng(12))
    assert a == b and a.vertical == b.vertical
    assert a.vertical != c.vertical


def test_an_average_that_jtg_cannot_sustain_is_refused_with_the_reason():
    # 80 km/h: 5 % for at most 700 m, then a 3 % relief section of 200 m: (35 + 6) / 900
    with pytest.raises(ValueError, match=r"average_grade 0.05 over .* averages 0.04556"):
        jtg_downgrade_sections(0.05, 300.0, 80.0, np.random.default_rng(0))
    # a short descent at the maximum grade is one section
    assert jtg_downgrade_sections(0.05, 20.0, 80.0, np.random.default_rng(0)) == ((0.05, 400.0),)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"average_grade": 0.0}, r"average_grade must be in \(0, 0.05\]"),
        ({"average_grade": 0.06}, r"average_grade must be in \(0, 0.05\]"),
        ({"average_grade": "steep"}, "average_grade must be a number"),
        ({"height_difference": 0.0}, r"height_difference must be in \(0, 4800\]"),
        ({"height_difference": 5000.0}, r"height_difference must be in \(0, 4800\]"),
        ({"height_difference": float("nan")}, "height_difference must be in"),
        ({"height_difference": 5.0}, r"height_difference / average_grade = 125 m must be in"),
        (
            {"average_grade": 0.005, "height_difference": 300.0},
            r"height_difference / average_grade = 60000 m must be in \[200, ",
        ),
        ({"design_speed": 150.0}, r"design_speed must be in \[20, 120\]"),
        ({"rng": 0}, "rng must be a numpy.random.Generator"),
    ],
)
def test_bad_arguments_raise_naming_the_field(kwargs, message):
    args = {
        "average_grade": 0.04,
        "height_difference": 300.0,
        "design_speed": 80.0,
        "rng": np.random.default_rng(0),
        **kwargs,
    }
    with pytest.raises(ValueError, match=message):
        jtg_downgrade(**args)
    with pytest.raises(ValueError, match=r"rng must be a numpy\.random\.Generator, got None"):
        jtg_downgrade(0.04, 300.0, 80.0)


def test_gsrs_segments_chain_as_computed_by_hand():
    # a hand-made road: level, 6 % for 1 mi, 3 % for 0.5 mi, level
    mi = METRES_PER_MILE
    vertical = (
        GradeSection(200.0, 0.0),
        GradeSection(mi, -0.06),
        GradeSection(0.5 * mi, -0.03),
        GradeSection(300.0, 0.0),
    )
    spec = RoadSpec(horizontal=(tangent(sum(s.length for s in vertical)),), vertical=vertical)
    segs = gsrs_segments(spec)
    assert [g for g, _ in segs] == [0.06, 0.03]
    assert [length for _, length in segs] == pytest.approx([1.0, 0.5], rel=1e-15)
    # GSRS (reference-data.md): 80,000 lb, 30 mph, T_0 150 F, ambient 90 F
    v, w = 30.0, 80000.0
    k1 = 1.5 * (1.1852 + 0.0331 * v)  # [1/h]
    k2 = 1.0 / (0.1602 + 0.0078 * v)  # [F/hp]
    drag = 459.35 + 0.132 * v**2  # [lb]
    t = 150.0
    for grade, length in ((0.06, 1.0), (0.03, 0.5)):
        hp = (w * grade - drag) * v / 375.0 - 63.3
        t = t + (90.0 - t + k2 * hp) * (1.0 - math.exp(-k1 * length / v))
    assert gsrs_profile_temperature(segs, v, w) == pytest.approx(t, abs=1e-9)
    # the chained value is not the single-segment one of the mean grade (the order matters)
    assert abs(gsrs_segment_temperature(0.05, 1.5, v, w) - t) > 1.0


def test_gsrs_segments_of_a_jtg_downgrade_chain_segment_by_segment():
    spec = jtg_downgrade(0.045, 300.0, 80.0, np.random.default_rng(5))
    segs = gsrs_segments(spec)
    metres = downgrade_segments(spec)
    assert [g for g, _ in segs] == [g for g, _ in metres]
    assert sum(s for _, s in segs) == pytest.approx(300.0 / 0.045 / METRES_PER_MILE, rel=1e-12)
    t = 150.0
    for grade, length_mi in segs:
        t = gsrs_segment_temperature(grade, length_mi, 25.0, 80000.0, t0_f=t)
    assert gsrs_profile_temperature(segs, 25.0, 80000.0) == t  # the same arithmetic
    # pairs (grade, length_m) are taken directly too; a road without a descent has none
    assert gsrs_segments(metres) == segs
    flat = RoadSpec(horizontal=(tangent(500.0),), vertical=(GradeSection(500.0, 0.0),))
    assert downgrade_segments(flat) == ()
    with pytest.raises(ValueError, match="no descent"):
        gsrs_segments(flat)
    with pytest.raises(ValueError, match=r"segments\[0\] must be a \(grade, length_m\) pair"):
        gsrs_segments([0.05])
    # the paper road: its one descent
    assert downgrade_segments(paper_road(slope=0.06)) == ((0.06, 2000.0),)
