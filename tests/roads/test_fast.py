"""The compiled ``Road.contact`` kernel against the numpy reference path: z, normal and theta on
many points of several roads (carriageway, shoulders, verges, off the corridor, near curvature
jumps and the road ends), the Fresnel port and alignment evaluation, shapes, determinism,
backend selection.

Tolerance: 1e-12 absolute (m for z, - for the normal). The kernel does the numpy path's
operations in the same order; what remains is rounding: numpy's SIMD complex product (used to
rotate points into a sample's frame) does not round like the plain formula on this machine, and
the 24-term Gauss-Legendre sum of nearly-circular compound spirals runs in another order (1 ulp
of x there, which the Newton refinement next to a jump carries into s and d). Measured: z within
2e-14 m, the normal within 5e-15 (1e-16 away from the compound spiral), theta identical.
"""

from __future__ import annotations

import timeit

import numpy as np
import pytest
from scipy.special import fresnel as scipy_fresnel

from truckgym.envs.roads import (
    AdhesionZone,
    GradeSection,
    Road,
    RoadSpec,
    RoughnessSpec,
    _fast,
    arc,
    clothoid,
    paper_road,
    random_highway,
    straight_grade,
    tangent,
)

pytestmark = pytest.mark.skipif(not _fast.AVAILABLE, reason="numba is not installed")

TOL = 1e-12


def _jump_road() -> Road:
    """Curvature jumps next to every element kind: tangent -> clothoid | arc (Fresnel branch),
    arc -> compound spiral 1/250 -> 1/251 (Gauss-Legendre branch) | arc | tangent."""
    spec = RoadSpec(
        (
            tangent(200.0),
            clothoid(60.0, 0.0, 1 / 300),
            arc(250.0, length=100.0),
            clothoid(100.0, 1 / 250, 1 / 251),
            arc(400.0, length=100.0, turn="right"),
            tangent(200.0),
        ),
        (GradeSection(300.0, 0.0), GradeSection(460.0, -0.05)),
        design_speed=60.0,
        roughness=RoughnessSpec.default(road_class="D"),
        zones=(AdhesionZone(250.0, 400.0, "snow", offset_min=-2.0, offset_max=4.0),),
    )
    return Road.build(spec, np.random.default_rng(4))


@pytest.fixture(scope="module")
def roads() -> dict[str, Road]:
    rng = np.random.default_rng(7)
    zones = (
        AdhesionZone(500.0, 700.0, "wet_asphalt"),
        AdhesionZone(600.0, 650.0, "ice", offset_min=-3.75, offset_max=0.0),
    )
    return {
        "paper": Road.build(
            paper_road(slope=0.06, road_class="C", adhesion="dry_asphalt", zones=zones),
            np.random.default_rng(11),
        ),
        # plain arcs: curvature jumps at both ends of each curve
        "paper_no_spirals": Road.build(
            paper_road(slope=0.06, road_class="C", zones=zones, spiral_length=0.0),
            np.random.default_rng(12),
        ),
        "highway": Road.build(random_highway(rng, length=3000, design_speed=80), rng),
        "straight": Road.build(
            straight_grade(length=1500.0, slope=0.08, adhesion="wet_asphalt"),
            np.random.default_rng(13),
        ),
        "jumps": _jump_road(),
    }


def _jumps(road: Road) -> np.ndarray:
    els = road.spec.horizontal
    return np.array(
        [road.alignment.starts[m] for m in range(1, len(els)) if els[m - 1].k_end != els[m].k_start]
    )


def _station_offsets(road: Road, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(s, d) covering the whole corridor and beyond, plus targeted sets."""
    q = np.random.default_rng(seed)
    xs = road.spec.cross_section
    hw, paved, L = xs.corridor_half_width, xs.paved_half_width, road.length
    parts = [
        # everywhere, including off the corridor and past both ends
        (q.uniform(-30.0, L + 30.0, 6000), q.uniform(-hw - 5.0, hw + 5.0, 6000)),
        # carriageway and shoulders
        (q.uniform(0.0, L, 3000), q.uniform(-paved, paved, 3000)),
        # around the paved edges, the wheel tracks and the corridor edges
        (
            q.uniform(0.0, L, 3000),
            q.choice([-hw, -paved, *road.track_offsets, paved, hw], 3000)
            + q.uniform(-0.05, 0.05, 3000),
        ),
        # near both ends
        (
            np.concatenate([q.uniform(-3.0, 3.0, 800), q.uniform(L - 3.0, L + 3.0, 800)]),
            q.uniform(-hw, hw, 1600),
        ),
    ]
    jumps = _jumps(road)
    if jumps.size:  # within a sample step (0.25 m) of a curvature jump, and a bit beyond
        parts.append((q.choice(jumps, 3000) + q.uniform(-0.6, 0.6, 3000), q.uniform(-hw, hw, 3000)))
    # zone edges
    for z in road.spec.zones:
        parts.append(
            (q.choice([z.start, z.end], 400) + q.uniform(-0.05, 0.05, 400), q.uniform(-hw, hw, 400))
        )
    s = np.concatenate([p[0] for p in parts])
    d = np.concatenate([p[1] for p in parts])
    return s, d


@pytest.mark.parametrize("name", ["paper", "paper_no_spirals", "highway", "straight", "jumps"])
def test_kernel_equals_the_numpy_path(roads, name):
    road = roads[name]
    s, d = _station_offsets(road, seed=len(name))
    x, y = road.world_xy(s, d)
    z0, n0, t0 = road.contact(x, y, backend="numpy")
    z1, n1, t1 = road.contact(x, y, backend="numba")
    np.testing.assert_allclose(z1, z0, rtol=0.0, atol=TOL)
    np.testing.assert_allclose(n1, n0, rtol=0.0, atol=TOL)
    np.testing.assert_array_equal(t1, t0)
    # the sets reach every branch: hash misses (k-d tree), Newton refinement, verges, zones
    _, _, i, _ = road._locate(x, y)
    if _jumps(road).size:
        assert road._near_jump[i].sum() > 100
    status = _fast.contact_kernel(x, y, _fast._NO_GUESS, _fast.tables(road))[-1]
    assert status > 100
    assert np.any(t0 == road._theta_verge)
    if road.spec.zones:
        assert len(np.unique(t0)) >= 2 + (len(road.spec.zones) > 1)


def test_the_jump_road_needs_every_alignment_branch(roads):
    # the refinement near its jumps evaluates tangents, arcs, a Fresnel clothoid and a compound
    # spiral beyond the Fresnel range (Gauss-Legendre); the kernel's evaluation matches numpy's
    road = roads["jumps"]
    al = road.alignment
    s = np.concatenate([np.linspace(-5.0, road.length + 5.0, 4001), _jumps(road)])
    ref = np.array(al.evaluate(s)).T
    t = _fast.tables(road)
    got = np.array([_fast._evaluate(v, t[7], t[8]) for v in s])
    np.testing.assert_allclose(got, ref, rtol=0.0, atol=TOL)
    # element 3, the compound spiral, starts at t = k0 / sqrt(pi |c|) beyond the Fresnel range
    assert abs(al._k0[3] / np.sqrt(np.pi * abs(al._c[3]))) > 4.0


def test_fresnel_is_scipys_bit_for_bit():
    x = np.concatenate(
        [
            np.linspace(-4.0, 4.0, 20001),
            np.random.default_rng(0).uniform(-4.0, 4.0, 20000),
            [0.0, 1.6, -1.6],
        ]
    )
    got = np.array([_fast.fresnel(v) for v in x])
    S, C = scipy_fresnel(x)
    np.testing.assert_array_equal(got[:, 0], S)
    np.testing.assert_array_equal(got[:, 1], C)


def test_shapes_match_the_numpy_path(roads):
    road = roads["paper"]
    x, y = road.world_xy(np.linspace(900.0, 905.0, 6), np.linspace(-3.0, 3.0, 6))
    for args, shape in [
        ((x, y), (6,)),
        ((x.reshape(2, 3), y.reshape(2, 3)), (2, 3)),
        ((float(x[0]), float(y[0])), ()),
        ((x[::2], y[::2]), (3,)),  # not contiguous
        ((list(x), list(y)), (6,)),
        ((x, float(y[0])), (6,)),  # broadcast
        ((x[:0], y[:0]), (0,)),
        ((np.broadcast_to(x, (2, 6)), np.broadcast_to(y, (2, 6))), (2, 6)),  # read-only
    ]:
        z, n, t = road.contact(*args, backend="numba")
        z0, n0, t0 = road.contact(*args, backend="numpy")
        assert z.shape == t.shape == shape and n.shape == (*shape, 3)
        assert z.dtype == n.dtype == t.dtype == np.float64
        np.testing.assert_allclose(z, z0, rtol=0.0, atol=TOL)
        np.testing.assert_allclose(n, n0, rtol=0.0, atol=TOL)
        np.testing.assert_array_equal(t, t0)


def test_deterministic_and_tables_cached(roads):
    road = roads["highway"]
    s, d = _station_offsets(road, seed=1)
    x, y = road.world_xy(s, d)
    a = road.contact(x, y)
    b = road.contact(x.copy(), y.copy())
    tab = _fast.tables(road)
    assert _fast.tables(road) is tab
    twin = Road(road.spec, road.profiles)  # the same road, its own tables
    c = twin.contact(x, y)
    for u, v, w in zip(a, b, c, strict=True):
        np.testing.assert_array_equal(u, v)
        np.testing.assert_array_equal(u, w)


def test_errors_and_backend_selection(roads, monkeypatch):
    road = roads["straight"]
    with pytest.raises(ValueError, match="x must be finite"):
        road.contact(np.array([0.0, np.nan]), np.zeros(2))
    with pytest.raises(ValueError, match="y must be finite"):
        road.contact(1.0, np.inf, backend="numba")
    with pytest.raises(ValueError, match="incompatible shapes"):
        road.contact(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="backend"):
        road.contact(0.0, 0.0, backend="fortran")
    x, y = road.world_xy(np.array([10.0, 700.0]), np.array([-1.0, 12.0]))
    ref = road.contact(x, y, backend="numpy")
    monkeypatch.setattr(_fast, "AVAILABLE", False)  # as without numba: auto is the numpy path
    for u, v in zip(road.contact(x, y), ref, strict=True):
        np.testing.assert_array_equal(u, v)
    with pytest.raises(ValueError, match="needs numba"):
        road.contact(x, y, backend="numba")


def test_kernel_is_faster_for_six_wheels(roads):
    road = roads["highway"]
    s6 = 1500.0 + np.array([0.0, 0.0, -4.08, -4.08, -5.48, -5.48])
    x6, y6 = road.world_xy(s6, road.spec.cross_section.lane_centre + np.array([0.92, -0.92] * 3))

    def per_call(backend: str) -> float:
        fn = lambda: road.contact(x6, y6, backend=backend)  # noqa: E731
        return min(timeit.repeat(fn, number=500, repeat=5)) / 500

    # measured ~15x; a generous bound for a loaded machine
    assert per_call("numba") < 0.5 * per_call("numpy")
