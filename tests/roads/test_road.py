"""Road queries: projection, height and normal, adhesion zones, preview, pose, determinism,
validation."""

from __future__ import annotations

import math
import timeit

import numpy as np
import pytest

from truckgym.envs.roads import (
    AdhesionZone,
    CrossSection,
    GradeSection,
    Road,
    RoadSpec,
    RoughnessSpec,
    arc,
    curve,
    paper_road,
    random_highway,
    tangent,
)


@pytest.fixture(scope="module")
def road():
    spec = paper_road(
        slope=0.06,
        road_class="C",
        zones=(
            AdhesionZone(500.0, 700.0, "wet_asphalt"),
            AdhesionZone(600.0, 650.0, "ice", offset_min=-3.75, offset_max=0.0),
        ),
    )
    return Road.build(spec, np.random.default_rng(11))


def _points(road, n=5000, seed=0, half=None):
    rng = np.random.default_rng(seed)
    half = road.spec.cross_section.corridor_half_width if half is None else half
    return rng.uniform(0, road.length, n), rng.uniform(-half, half, n)


def test_station_offset_round_trip(road):
    s, d = _points(road)
    x, y = road.world_xy(s, d)
    s2, d2 = road.station_offset(x, y)
    # osculating-circle projection from the nearest 0.25 m sample: error ~ dk/ds u^3 / 6
    np.testing.assert_allclose(s2, s, atol=1e-5)
    np.testing.assert_allclose(d2, d, atol=1e-6)


def test_station_offset_next_to_a_curvature_jump():
    # tangent straight into a 250 m arc (no clothoid): the sample circle across the joint would
    # be off by |u k d| (2.4 mm at d = -5 m); the Newton refinement on the exact centreline
    # brings it back to rounding
    spec = RoadSpec(
        (tangent(300.0), arc(250.0, length=300.0), tangent(300.0)),
        (GradeSection(900.0, 0.0),),
        roughness=RoughnessSpec.default(road_class=None),
    )
    r = Road.build(spec, np.random.default_rng(0))
    s = np.linspace(299.0, 301.0, 2001)
    d = np.full_like(s, -5.0)
    s2, d2 = r.station_offset(*r.world_xy(s, d))
    assert np.max(np.abs(s2 - s)) < 1e-8 and np.max(np.abs(d2 - d)) < 1e-8


def test_height_matches_the_surface_model(road):
    s, d = _points(road)
    x, y = road.world_xy(s, d)
    np.testing.assert_allclose(road.height(x, y), road.height_sd(s, d), atol=1e-6)
    # outside the right track the roughness is held, so across it only the crossfall acts
    xs = road.spec.cross_section
    s_t = np.array([100.0, 2500.0])  # tangents: crossfall drains right
    z0 = road.height_sd(s_t, road.track_offsets[1])
    z1 = road.height_sd(s_t, road.track_offsets[1] - 1.0)
    np.testing.assert_allclose(z0 - z1, xs.crossfall * 1.0, atol=1e-12)  # same track profile


def test_superelevation_on_the_arcs(road):
    xs = road.spec.cross_section
    lim = road.spec.limits
    # arc 1 turns left (inside left: lower), arc 2 right; AASHTO method 1 e = e_max R_lim / R
    s_arc1 = 160.0 + 100.0 + 100.0
    s_arc2 = road.spec.horizontal_alignment().starts[6] + 100.0
    e1 = xs.max_superelevation * lim.min_radius_limit / 500.0
    e2 = xs.max_superelevation * lim.min_radius_limit / 528.0
    assert road.cross_slope(s_arc1) == pytest.approx(-e1)
    assert road.cross_slope(s_arc2) == pytest.approx(e2)
    # runoff along the clothoid: linear from +crossfall to -e1
    s = np.linspace(160.0, 260.0, 11)
    np.testing.assert_allclose(
        road.cross_slope(s), xs.crossfall - (xs.crossfall + e1) * (s - 160.0) / 100.0, atol=1e-12
    )


def test_normal_matches_finite_differences(road):
    s, d = _points(road, 2000, seed=3)
    x, y = road.world_xy(s, d)
    _z, n = road.height_normal(x, y)
    np.testing.assert_allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-14)
    eps = 1e-6
    gx = (road.height(x + eps, y) - road.height(x - eps, y)) / (2 * eps)
    gy = (road.height(x, y + eps) - road.height(x, y - eps)) / (2 * eps)
    # central differences of a piecewise bilinear surface: exact away from the cell edges,
    # so compare where both probes stay inside one cell (the vast majority)
    ok = np.abs(-n[:, 0] / n[:, 2] - gx) < 1e-6
    assert ok.mean() > 0.995
    np.testing.assert_allclose((-n[:, 1] / n[:, 2])[ok], gy[ok], atol=1e-5)


def test_height_normal_shapes_and_speed(road):
    x, y = road.world_xy(np.full(6, 1000.0), np.linspace(-3, 3, 6))
    z, n = road.height_normal(x, y)
    assert z.shape == (6,) and n.shape == (6, 3)
    z2, n2 = road.height_normal(x.reshape(2, 3), y.reshape(2, 3))
    assert z2.shape == (2, 3) and n2.shape == (2, 3, 3)
    zs, ns = road.height_normal(float(x[0]), float(y[0]))
    assert zs.shape == () and ns.shape == (3,)
    t = min(timeit.repeat(lambda: road.height_normal(x, y), number=2000, repeat=3)) / 2000
    # generous bound for a loaded CI machine; the benchmark reports ~60-100 us
    assert t < 1e-3


def test_adhesion_zones(road):
    lane = road.spec.cross_section.lane_centre
    pts = {
        (400.0, lane): 1.0,  # dry asphalt
        (550.0, lane): 0.7,  # wet patch in the first curve
        (620.0, lane): 0.12,  # ice on the right lanes inside the wet patch (later zone wins)
        (620.0, 1.0): 0.7,  # left lane: wet only
        (400.0, 10.0): 0.45,  # grass verge
    }
    s = np.array([k[0] for k in pts])
    d = np.array([k[1] for k in pts])
    x, y = road.world_xy(s, d)
    np.testing.assert_allclose(road.adhesion(x, y), list(pts.values()))
    assert np.all(road.condition_index_sd(s, d) == [0, 2, 3, 2, 1])


def test_preview_and_pose(road):
    g, k = road.preview(1000.0, np.arange(0.0, 3001.0, 500.0))
    assert g.shape == k.shape == (7,)
    st = np.minimum(1000.0 + np.arange(0.0, 3001.0, 500.0), road.length)
    np.testing.assert_array_equal(g, road.grade(st))
    np.testing.assert_array_equal(k, road.curvature(st))
    g2, _ = road.preview(np.array([0.0, 100.0]), np.array([0.0, 10.0, 20.0]))
    assert g2.shape == (2, 3)
    pos, yaw = road.pose(300.0)
    s, d = road.station_offset(pos[0], pos[1])
    assert float(s) == pytest.approx(300.0, abs=1e-6)
    assert float(d) == pytest.approx(road.spec.cross_section.lane_centre, abs=1e-6)
    assert pos[2] == pytest.approx(float(road.height(pos[0], pos[1])), abs=1e-9)
    assert yaw == pytest.approx(float(road.heading(300.0)))


def test_same_seed_same_road_different_seed_different_road():
    def build(seed):
        rng = np.random.default_rng(seed)
        return Road.build(random_highway(rng, 2000.0, road_class="D"), rng)

    a, b, c = build(5), build(5), build(6)
    s, d = _points(a, 500)
    x, y = a.world_xy(s, d)
    assert np.array_equal(a.profiles, b.profiles)
    assert np.array_equal(a.height(x, y), b.height(x, y))
    assert np.array_equal(a.normal(x, y), b.normal(x, y))
    assert a.spec != c.spec
    rng1, rng2 = np.random.default_rng(1), np.random.default_rng(2)
    spec = paper_road(road_class="C")
    r1, r2 = Road.build(spec, rng1), Road.build(spec, rng2)
    assert not np.allclose(r1.profiles, r2.profiles)
    assert abs(np.corrcoef(r1.profiles[0], r2.profiles[0])[0, 1]) < 0.3


def _spec(**kw):
    base = {"horizontal": (tangent(500.0),), "vertical": (GradeSection(500.0, -0.05),)}
    base.update(kw)
    return RoadSpec(**base)


@pytest.mark.parametrize(
    "make,match",
    [
        (lambda: tangent(-10.0), "length"),
        (lambda: _spec(roughness=RoughnessSpec.default(road_class="Z")), "road_class"),
        (
            lambda: _spec(
                horizontal=(tangent(100.0), *curve(150.0, 30.0, 70.0), tangent(100.0)),
                vertical=(GradeSection(200 + 150 * math.pi / 6 + 70, 0.0),),
            ),
            "horizontal\\[1\\].*below the minimum 250",
        ),
        (lambda: _spec(surface=1.5), "surface"),
        (lambda: _spec(surface=0.0), "surface"),
        (lambda: _spec(surface="mud"), "surface"),
        (lambda: AdhesionZone(10.0, 20.0, -0.1), "condition"),
        (lambda: AdhesionZone(30.0, 20.0), "end"),
        (lambda: _spec(zones=(AdhesionZone(400.0, 600.0),)), "zones\\[0\\]"),
        (lambda: _spec(vertical=(GradeSection(400.0, 0.0),)), "vertical"),
        (lambda: _spec(design_speed=150.0), "design_speed"),
        (lambda: CrossSection.default(lane_width=1.0), "lane_width"),
        (lambda: CrossSection.default(travel_lane=2), "travel_lane"),
        (lambda: RoughnessSpec.default(dx=0.5), "band"),
    ],
)
def test_bad_specs_raise_naming_the_field(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_queries_refuse_nan():
    r = Road.build(
        _spec(roughness=RoughnessSpec.default(road_class=None)), np.random.default_rng(0)
    )
    with pytest.raises(ValueError, match="x must be finite"):
        r.height(np.nan, 0.0)
    with pytest.raises(ValueError, match="incompatible shapes"):
        r.height(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="rng"):
        Road.build(r.spec, 0)


def test_points_off_the_corridor_and_beyond_the_ends():
    r = Road.build(
        _spec(roughness=RoughnessSpec.default(road_class=None)), np.random.default_rng(0)
    )
    s, d = r.station_offset([-20.0, 520.0, 250.0], [1.0, -2.0, 80.0])
    np.testing.assert_allclose(s, [-20.0, 520.0, 250.0], atol=1e-9)
    np.testing.assert_allclose(d, [1.0, -2.0, 80.0], atol=1e-9)
    # beyond the ends the grade and cross slope continue: straight extrapolation
    z = r.height([-20.0, 520.0], [0.0, 0.0])
    np.testing.assert_allclose(z, [0.05 * 20.0, -0.05 * 520.0], atol=1e-9)
