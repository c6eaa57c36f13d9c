"""OpenDRIVE import and export: closed-form geometry, profiles, lanes, routes, errors, warnings,
the round trip of our own roads, and an env driving an imported road."""

from __future__ import annotations

import importlib.metadata
import math
import warnings

import numpy as np
import pytest

from truckgym.envs.roads import Road, paper_road, random_highway, straight_grade
from truckgym.envs.roads.opendrive import opendrive_spec
from truckgym.envs.roads.sampled import ImportWarning

LANES = """<lanes>{offset}<laneSection s="0"><left><lane id="1" type="driving"><width sOffset="0"
a="3.5" b="0" c="0" d="0"/></lane></left><center><lane id="0" type="none"/></center><right>
<lane id="-1" type="driving"><width sOffset="0" a="3.5" b="0" c="0" d="0"/></lane>
<lane id="-2" type="{t2}"><width sOffset="0" a="{w2}" b="{b2}" c="0" d="0"/></lane>
<lane id="-3" type="shoulder"><width sOffset="0" a="2.0" b="0" c="0" d="0"/></lane>
</right></laneSection></lanes>"""


def road_xml(
    rid="1",
    geometry=None,
    length=200.0,
    x=0.0,
    y=0.0,
    hdg=0.0,
    elevation="",
    lateral="",
    link="",
    extra="",
    offset="",
    t2="driving",
    w2="3.25",
    b2="0",
    junction="-1",
) -> str:
    geometry = geometry or (
        f'<geometry s="0" x="{x}" y="{y}" hdg="{hdg}" length="{length}"><line/></geometry>'
    )
    return (
        f'<road id="{rid}" length="{length}" junction="{junction}"><link>{link}</link>'
        f"<planView>{geometry}</planView><elevationProfile>{elevation}</elevationProfile>"
        f"<lateralProfile>{lateral}</lateralProfile>"
        + LANES.format(offset=offset, t2=t2, w2=w2, b2=b2)
        + f"{extra}</road>"
    )


def xodr(tmp_path, *roads, top="", name="t.xodr") -> str:
    text = (
        '<?xml version="1.0"?><OpenDRIVE><header revMajor="1" revMinor="6"/>'
        + "".join(roads)
        + top
        + "</OpenDRIVE>"
    )
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def load(path, **kw) -> Road:
    with warnings.catch_warnings():
        warnings.simplefilter("error", ImportWarning)
        return Road.from_opendrive(path, road_class=None, **kw)


# ------------------------------------------------------------------ plan view
def test_a_line_is_a_straight_of_its_length_placed_where_the_file_puts_it(tmp_path):
    road = load(xodr(tmp_path, road_xml(length=250.0, x=10.0, y=-5.0, hdg=0.3)))
    assert road.length == 250.0
    assert np.allclose(road.curvature(np.linspace(0, 250, 11)), 0.0)
    pl = road.spec.placement
    assert (pl.x, pl.y, pl.heading) == (10.0, -5.0, 0.3)
    x, y, _ = road.centreline(250.0)
    assert pl.to_world(float(x), float(y))[:2] == pytest.approx(
        (10.0 + 250 * math.cos(0.3), -5.0 + 250 * math.sin(0.3)), abs=1e-9
    )


def test_an_arc_turns_length_over_radius(tmp_path):
    r, L = 300.0, 200.0
    geo = f'<geometry s="0" x="0" y="0" hdg="0" length="{L}"><arc curvature="{1 / r}"/></geometry>'
    road = load(xodr(tmp_path, road_xml(geometry=geo, length=L)))
    assert road.alignment.end_heading == pytest.approx(L / r, abs=1e-12)
    x, y, _ = road.centreline(L)
    phi = L / r
    assert (float(x), float(y)) == pytest.approx(
        (r * math.sin(phi), r * (1 - math.cos(phi))), abs=1e-9
    )


def test_a_spirals_curvature_is_linear_in_s(tmp_path):
    L, k1 = 120.0, 1 / 250.0
    geo = (
        f'<geometry s="0" x="0" y="0" hdg="0" length="{L}"><spiral curvStart="0" '
        f'curvEnd="{k1}"/></geometry>'
    )
    road = load(xodr(tmp_path, road_xml(geometry=geo, length=L)))
    s = np.linspace(0.0, L, 13)
    assert np.allclose(road.curvature(s), k1 * s / L, atol=1e-15)
    assert road.alignment.end_heading == pytest.approx(0.5 * k1 * L, abs=1e-12)


def _ppoly(U, V, p):
    return (sum(c * p**i for i, c in enumerate(U)), sum(c * p**i for i, c in enumerate(V)))


@pytest.mark.parametrize("p_range", ["normalized", "arcLength"])
def test_a_param_poly3_follows_its_polynomial(tmp_path, p_range):
    U, V = (0.0, 150.0, -10.0, 2.0), (0.0, 0.0, 12.0, -4.0)
    p_end = 1.0
    # its arc length, by fine quadrature
    p = np.linspace(0.0, 1.0, 200001)
    du = U[1] + 2 * U[2] * p + 3 * U[3] * p**2
    dv = V[1] + 2 * V[2] * p + 3 * V[3] * p**2
    sp = np.hypot(du, dv)
    s_of_p = np.concatenate(([0.0], np.cumsum(0.5 * (sp[1:] + sp[:-1]) * np.diff(p))))
    L = float(s_of_p[-1])
    if p_range == "arcLength":  # the same curve in p' = p * L
        U = tuple(c / L**i for i, c in enumerate(U))
        V = tuple(c / L**i for i, c in enumerate(V))
        p_end = L
    attrs = " ".join(f'{n}U="{u!r}" {n}V="{v!r}"' for n, u, v in zip("abcd", U, V, strict=True))
    geo = (
        f'<geometry s="0" x="0" y="0" hdg="0" length="{L!r}"><paramPoly3 {attrs} '
        f'pRange="{p_range}"/></geometry>'
    )
    road = load(xodr(tmp_path, road_xml(geometry=geo, length=L)))
    assert road.length == pytest.approx(L, abs=1e-6)
    pick = np.linspace(0, len(p) - 1, 41).astype(int)
    xe, ye = _ppoly(U, V, p[pick] * p_end)
    x, y, _ = road.centreline(np.minimum(s_of_p[pick], road.length))
    assert np.max(np.hypot(x - xe, y - ye)) < 1e-3  # [m]
    end_heading = math.atan2(dv[-1], du[-1])
    assert road.heading(road.length) == pytest.approx(end_heading, abs=1e-9)


# ------------------------------------------------------------------ profiles and lanes
def test_elevation_follows_cubic_records(tmp_path):
    el = (
        '<elevation s="0" a="100" b="0.02" c="-1e-4" d="2e-7"/>'
        '<elevation s="300" a="{a}" b="{b}" c="{c}" d="0"/>'
    )
    a, b, c, d = 100, 0.02, -1e-4, 2e-7
    z300 = a + b * 300 + c * 300**2 + d * 300**3
    g300 = b + 2 * c * 300 + 3 * d * 300**2
    c300 = c + 3 * d * 300
    road = load(xodr(tmp_path, road_xml(length=500.0, elevation=el.format(a=z300, b=g300, c=c300))))
    s = np.linspace(0.0, 300.0, 601)
    z_exp = a + b * s + c * s**2 + d * s**3
    assert road.spec.placement.z == 100.0
    assert np.max(np.abs(road.elevation(s) + 100.0 - z_exp)) < 1e-6  # [m]
    assert np.max(np.abs(road.grade(s) - (b + 2 * c * s + 3 * d * s**2))) < 2e-6
    s2 = np.linspace(300.0, 500.0, 101)
    u = s2 - 300
    assert np.allclose(road.elevation(s2) + 100.0, z300 + g300 * u + c300 * u**2, atol=1e-6)


def test_superelevation_is_the_cross_slope_tan_phi(tmp_path):
    lat = '<superelevation s="0" a="0.02" b="1e-4" c="-1e-6" d="2e-9"/>'
    road = load(xodr(tmp_path, road_xml(length=400.0, lateral=lat)))
    s = np.linspace(0.0, 400.0, 801)
    phi = 0.02 + 1e-4 * s - 1e-6 * s**2 + 2e-9 * s**3
    assert np.max(np.abs(road.cross_slope(s) - np.tan(phi))) < 2e-6


def test_lane_width_and_offset(tmp_path):
    off = '<laneOffset s="0" a="0.5" b="0" c="0" d="0"/>'
    path = xodr(tmp_path, road_xml(offset=off))
    xs = load(path).spec.cross_section  # default: the outermost driving lane, -2
    assert xs.lane_width == 3.25
    assert xs.lane_centre == pytest.approx(0.5 - 3.5 - 3.25 / 2)
    assert xs.shoulder_width == 2.0
    xs1 = load(path, lane=-1).spec.cross_section
    assert (xs1.lane_width, xs1.lane_centre) == (3.5, pytest.approx(0.5 - 1.75))


# ------------------------------------------------------------------ routes
def _three_roads(tmp_path, second_reversed=False, broken=False):
    L1, L2, L3 = 100.0, 150.0, 120.0
    k = 1 / 400.0
    r1 = road_xml(
        "1",
        length=L1,
        elevation='<elevation s="0" a="50" b="-0.03" c="0" d="0"/>',
        link='<successor elementType="road" elementId="2" contactPoint="%s"/>'
        % ("end" if second_reversed else "start"),
    )
    x1, z1 = L1, 50 - 0.03 * L1
    phi = L2 * k
    ex, ey = x1 + math.sin(phi) / k, (1 - math.cos(phi)) / k
    if not second_reversed:
        geo2 = (
            f'<geometry s="0" x="{x1}" y="0" hdg="0" length="{L2}"><arc curvature="{k}"/>'
            "</geometry>"
        )
        el2 = f'<elevation s="0" a="{z1}" b="-0.03" c="0" d="0"/>'
        link2 = (
            '<predecessor elementType="road" elementId="1" contactPoint="end"/>'
            '<successor elementType="road" elementId="3" contactPoint="start"/>'
        )
    else:  # the same arc, stored from its far end (driven backwards it turns left)
        geo2 = (
            f'<geometry s="0" x="{ex!r}" y="{ey!r}" hdg="{phi + math.pi!r}" length="{L2}">'
            f'<arc curvature="{-k}"/></geometry>'
        )
        el2 = f'<elevation s="0" a="{z1 - 0.03 * L2!r}" b="0.03" c="0" d="0"/>'
        link2 = (
            '<successor elementType="road" elementId="1" contactPoint="end"/>'
            '<predecessor elementType="road" elementId="3" contactPoint="start"/>'
        )
    r2 = road_xml("2", geometry=geo2, length=L2, elevation=el2, link=link2)
    if second_reversed:  # its lanes mirrored too: the travel lanes are its left lanes
        r2 = (
            r2.replace("<left>", "<L>")
            .replace("</left>", "</L>")
            .replace("<right>", "<left>")
            .replace("</right>", "</left>")
            .replace("<L>", "<right>")
            .replace("</L>", "</right>")
            .replace('id="-', 'id="+')
            .replace('lane id="1"', 'lane id="-1"')
            .replace('id="+', 'id="')
        )
    r3 = road_xml(
        "3",
        length=L3,
        x=ex,
        y=ey,
        hdg=phi,
        elevation=f'<elevation s="0" a="{z1 - 0.03 * L2!r}" b="-0.03" c="0" d="0"/>',
        link=""
        if broken
        else '<predecessor elementType="road" elementId="2" '
        'contactPoint="%s"/>' % ("start" if second_reversed else "end"),
    )
    if broken:
        r1 = r1.replace('elementId="2"', 'elementId="9"')
        r2 = r2.replace('elementId="1"', 'elementId="8"')
    return xodr(tmp_path, r1, r2, r3), (L1, L2, L3), k


@pytest.mark.parametrize("second_reversed", [False, True])
def test_a_route_follows_the_links(tmp_path, second_reversed):
    path, (L1, L2, L3), k = _three_roads(tmp_path, second_reversed)
    road = load(path, route=["1", "2", 3])
    assert road.length == pytest.approx(L1 + L2 + L3)
    assert road.curvature(L1 + 0.5 * L2) == pytest.approx(k)
    assert road.alignment.end_heading == pytest.approx(L2 * k)
    s = np.linspace(0.0, road.length, 371)
    assert np.allclose(road.grade(s), -0.03, atol=1e-12)
    assert road.elevation(road.length) == pytest.approx(-0.03 * road.length)
    assert road.spec.cross_section.lane_centre == pytest.approx(-3.5 - 3.25 / 2)


def test_errors_name_the_element(tmp_path):
    path, _, _ = _three_roads(tmp_path, broken=True)
    with pytest.raises(ValueError, match=r"road '1' does not link to road '2'.*successor"):
        opendrive_spec(path, route=["1", "2"])
    with pytest.raises(ValueError, match=r"route\[1\]: no <road id='7'>"):
        opendrive_spec(path, route=["1", "7"])
    with pytest.raises(ValueError, match=r"no <road id='7'>"):
        opendrive_spec(path, road_id="7")
    with pytest.raises(ValueError, match="has 3 roads"):
        opendrive_spec(path)
    bad = tmp_path / "bad.xodr"
    bad.write_text("<OpenDRIVE><header/><road id='1'")
    with pytest.raises(ValueError, match="not well-formed XML"):
        opendrive_spec(bad)
    bad.write_text("<OpenSCENARIO/>")
    with pytest.raises(ValueError, match="root element must be <OpenDRIVE>"):
        opendrive_spec(bad)
    with pytest.raises(ValueError, match="does not exist"):
        opendrive_spec(tmp_path / "none.xodr")
    cases = [
        (
            '<geometry s="0" x="0" y="0" hdg="0"><line/></geometry>',
            r"<geometry s='0'> \(line 1\): attribute 'length' is missing",
        ),
        (
            '<geometry s="0" x="0" y="zero" hdg="0" length="200"><line/></geometry>',
            r"attribute 'y' must be a number, got 'zero'",
        ),
        (
            '<geometry s="0" x="0" y="0" hdg="0" length="200"><clothoid/></geometry>',
            r"unknown geometry <clothoid>",
        ),
        (
            '<geometry s="0" x="0" y="0" hdg="0" length="100"><line/></geometry>'
            '<geometry s="120" x="100" y="0" hdg="0" length="80"><line/></geometry>',
            r"<geometry s='120'>.*starts at s = 120 m but the previous geometry ends at 100 m",
        ),
        (
            '<geometry s="0" x="0" y="0" hdg="0" length="200"><arc curvature="0.5"/></geometry>',
            r"<arc>: curvature 0.5 1/m is beyond",
        ),
    ]
    for geo, msg in cases:
        with pytest.raises(ValueError, match=msg):
            opendrive_spec(xodr(tmp_path, road_xml(geometry=geo)))
    with pytest.raises(ValueError, match=r"no lane of type 'driving' on the right"):
        opendrive_spec(
            xodr(tmp_path, road_xml(t2="driving").replace('type="driving"', 'type="sidewalk"'))
        )
    with pytest.raises(ValueError, match=r"lane -2: <border> is not supported"):
        opendrive_spec(
            xodr(
                tmp_path,
                road_xml().replace(
                    '<width sOffset="0" a="3.25" b="0" c="0" d="0"/>',
                    '<border sOffset="0" a="3.25" b="0" c="0" d="0"/>',
                ),
            )
        )
    with pytest.raises(ValueError, match=r"no lane -4"):
        opendrive_spec(xodr(tmp_path, road_xml()), lane=-4)
    with pytest.raises(ValueError, match="lane must be a non-zero lane id"):
        opendrive_spec(xodr(tmp_path, road_xml()), lane=0)


def test_unsupported_content_is_warned_about_by_name(tmp_path):
    junction = '<junction id="7" name="j"><connection id="0" incomingRoad="1"/></junction>'
    objects = (
        '<objects><object id="o1" s="10" t="5"/></objects><signals><signal id="s1"/></signals>'
    )
    path = xodr(tmp_path, road_xml(extra=objects), top=junction)
    with pytest.warns(ImportWarning) as rec:
        Road.from_opendrive(path, road_class=None)
    text = " | ".join(str(w.message) for w in rec)
    assert "<junction id='7'>" in text
    assert "road '1': <objects>" in text and "road '1': <signals>" in text


def test_repairs_are_warned_about(tmp_path):
    kink = (
        '<elevation s="0" a="0" b="0" c="0" d="0"/><elevation s="100" a="0" b="-0.04" c="0" d="0"/>'
    )
    with pytest.warns(ImportWarning, match=r"<elevation s='100'>.*grade jumps by -0.04000"):
        road = Road.from_opendrive(xodr(tmp_path, road_xml(elevation=kink)), road_class=None)
    assert road.grade(199.0) == pytest.approx(-0.04)
    with pytest.warns(ImportWarning, match=r"lane width varies from 3.250 to 3.450"):
        Road.from_opendrive(xodr(tmp_path, road_xml(b2="0.001")), road_class=None)


# ------------------------------------------------------------------ export and round trip
def _roads():
    rng = np.random.default_rng(3)
    return [
        paper_road(slope=0.06, road_class=None),
        straight_grade(1500.0, 0.05, None),
        random_highway(rng, length=4000.0, road_class=None),
    ]


@pytest.mark.parametrize("k", range(3))
def test_round_trip_reproduces_centreline_elevation_and_crossfall(tmp_path, k):
    spec = _roads()[k]
    road = Road.build(spec, np.random.default_rng(0))
    path = road.to_opendrive(tmp_path / "out.xodr")
    back = load(path)
    s = np.linspace(0.0, road.length, 40001)
    x0, y0, z0 = road.centreline(s)
    x1, y1, z1 = back.centreline(s)
    assert abs(back.length - road.length) < 1e-6
    assert np.max(np.hypot(x1 - x0, y1 - y0)) < 0.01  # [m]
    assert np.max(np.abs(z1 - z0)) < 1e-3  # [m]
    cs = np.abs(np.arctan(back.cross_slope(s)) - np.arctan(road.cross_slope(s)))
    assert np.max(cs) < 1e-4  # [rad]
    assert back.spec.cross_section.lane_centre == pytest.approx(spec.cross_section.lane_centre)
    # and again: the imported road exports to the same file content (placement kept)
    again = load(back.to_opendrive(tmp_path / "again.xodr"))
    assert np.max(np.abs(again.elevation(s) - z0)) < 1e-3


def test_export_is_valid_against_the_asam_schema(tmp_path):
    try:
        dist = importlib.metadata.distribution("scenariogeneration")
    except importlib.metadata.PackageNotFoundError:
        pytest.skip("the OpenDRIVE XSD ships with scenariogeneration, not installed")
    xsd = dist.locate_file("schemas/opendrive_17_core.xsd")
    if not xsd.exists():
        pytest.skip("scenariogeneration has no OpenDRIVE 1.7 schema")
    from lxml import etree

    schema = etree.XMLSchema(etree.parse(str(xsd)))
    road = Road.build(paper_road(slope=0.04, road_class=None), np.random.default_rng(0))
    doc = etree.parse(str(road.to_opendrive(tmp_path / "p.xodr")))
    assert schema.validate(doc), schema.error_log


def test_an_env_drives_an_imported_road(tmp_path):
    from truckgym.envs.downhill import CustomRoadEnv

    geo = (
        '<geometry s="0" x="0" y="0" hdg="0" length="200"><line/></geometry>'
        '<geometry s="200" x="200" y="0" hdg="0" length="300"><arc curvature="0.002"/>'
        "</geometry>"
    )
    el = '<elevation s="0" a="300" b="-0.04" c="0" d="0"/>'
    spec = opendrive_spec(
        xodr(tmp_path, road_xml(geometry=geo, length=500.0, elevation=el)), road_class="C"
    )
    env = CustomRoadEnv(spec, action_mode="target_speed")
    try:
        obs, info = env.reset(seed=0)
        for _ in range(3):
            obs, _, _, _, info = env.step(np.array([0.0], np.float32))
        assert np.all(np.isfinite(obs)) and info["station"] > 0.0
    finally:
        env.close()
