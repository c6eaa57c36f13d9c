"""The speed-limit profile (truckgym.eval.speed_profile): sign rounding, segment merging, the
binding criterion, the CSV / GeoJSON schema, bad input, and one short end-to-end run."""

from __future__ import annotations

import csv
import itertools
import json

import numpy as np
import pytest

from truckgym.eval import speed_profile as sp
from truckgym.eval.speed_profile import geo


# ----------------------------------------------------------------------------- sign rules
def test_sign_floor_rounds_down_within_range():
    v = sp.sign_floor([0.0, 19.9, 20.0, 47.3, 49.999, 50.0, 63.0, 99.0, 140.0, np.inf])
    assert v.tolist() == [20, 20, 20, 40, 40, 50, 60, 90, 100, 100]
    assert sp.sign_floor(57.0, step=5.0, lo=10.0, hi=80.0) == 55.0
    with pytest.raises(ValueError, match="speed_kmh"):
        sp.sign_floor([np.nan])


def test_params_from_asset_and_ranges():
    p = sp.SignParams.from_asset()
    assert p.sign_step == 10.0 and p.min_segment_length > 0
    with pytest.raises(ValueError, match="min_sign_speed"):
        sp.SignParams.from_asset(min_sign_speed=25.0)
    with pytest.raises(ValueError, match="ltr_design"):
        sp.SignParams.from_asset(ltr_design=1.2)


def _stations(n=101, step=10.0):
    return np.arange(n) * step


def test_merge_breaks_where_the_value_changes():
    s = _stations()  # 0..1000 m
    v = np.where(s < 500, 80.0, 60.0)
    b = np.where(s < 500, "cap", "brake")
    segs = sp.merge_segments(s, v, b, 300.0)
    assert [(g.start, g.end, g.sign, g.binding) for g in segs] == [
        (0.0, 500.0, 80.0, "cap"),
        (500.0, 1000.0, 60.0, "brake"),
    ]


def test_merge_short_fast_segment_takes_slower_neighbour():
    s = _stations()
    v = np.full(len(s), 60.0)
    v[(s >= 400) & (s < 500)] = 80.0  # a 100 m faster stretch
    segs = sp.merge_segments(s, v, ["stop"] * len(s), 300.0)
    assert [g.sign for g in segs] == [60.0]


def test_merge_short_dip_grows_to_min_length_and_never_raises():
    s = _stations()
    v = np.full(len(s), 80.0)
    dip = (s >= 600) & (s < 650)  # a 50 m curve at 50 km/h
    v[dip] = 50.0
    b = np.where(dip, "curve", "cap")
    segs = sp.merge_segments(s, v, b, 300.0)
    assert all(g.length >= 300.0 - 1e-9 for g in segs)
    low = next(g for g in segs if g.sign == 50.0)
    assert low.binding == "curve" and low.start <= 600.0 and low.end >= 650.0
    signed, _ = sp.per_station(segs, s)
    assert np.all(signed <= v + 1e-12)  # no station faster than its own limit


def test_merge_random_traces_keep_min_length_and_safety():
    rng = np.random.default_rng(3)
    s = _stations(301)
    for _ in range(20):
        v = rng.choice([40.0, 50.0, 60.0, 70.0, 80.0], size=len(s))
        v = np.repeat(v[::10], 10)[: len(s)]  # 100 m steps
        segs = sp.merge_segments(s, v, ["brake"] * len(s), 300.0)
        assert all(g.length >= 300.0 - 1e-9 for g in segs)
        assert segs[0].start == 0.0 and segs[-1].end == s[-1]
        assert all(a.end == b.start and a.sign != b.sign for a, b in itertools.pairwise(segs))
        signed, _ = sp.per_station(segs, s)
        assert np.all(signed <= v + 1e-12)


def test_merge_bad_input_names_it():
    with pytest.raises(ValueError, match="stations must increase"):
        sp.merge_segments([0.0, 0.0, 1.0], [1, 1, 1], ["a"] * 3, 10.0)
    with pytest.raises(ValueError, match="min_length"):
        sp.merge_segments([0.0, 1.0], [1, 1], ["a"] * 2, -1.0)


def test_lead_moves_a_drop_upstream_by_the_deceleration_distance():
    s = _stations()
    v = np.where(s < 800, 80.0, 40.0)
    led, b = sp.lead_signs(s, v, 0.5, np.where(s < 800, "cap", "curve"))
    need = ((80 / 3.6) ** 2 - (40 / 3.6) ** 2) / (2 * 0.5)  # [m] 370 m
    first_low = s[np.argmax(led == 40.0)]
    assert 800.0 - need - 10.0 <= first_low <= 800.0 - need + 10.0
    assert b[np.argmax(led == 40.0)] == "curve"
    assert np.all(led <= v)


def test_allowed_speed_after_a_lower_sign():
    segs = [sp.Segment(0.0, 500.0, 80.0, "cap"), sp.Segment(500.0, 1500.0, 40.0, "curve")]
    v = sp.allowed_speed(segs, [100.0, 500.0, 600.0, 1000.0], 0.5)
    d = ((80 / 3.6) ** 2 - (40 / 3.6) ** 2) / (2 * 0.5)  # [m] 370 m to slow down
    assert v[0] == 80.0 and abs(v[1] - 80.0) < 1e-9 and 40.0 < v[2] < 80.0
    assert v[3] == 40.0 and 500.0 + d < 1000.0


def test_binding_criterion_names():
    lim = {
        "brake": np.array([50.0, 90.0, 90.0, 70.0]),
        "stop": np.array([60.0, 80.0, 90.0, 70.0]),
        "stability": np.array([np.inf] * 4),
        "curve": np.array([70.0, 85.0, 40.0, np.inf]),
        "comfort": np.array([np.inf] * 4),
    }
    assert sp.binding_criterion(lim, 100.0).tolist() == ["brake", "stop", "curve", "brake"]
    assert sp.binding_criterion(lim, 60.0).tolist() == ["brake", "cap", "curve", "cap"]
    assert set(sp.BINDING) == {"brake", "stop", "comfort", "stability", "curve", "cap"}
    with pytest.raises(ValueError, match="keyed by"):
        sp.binding_criterion({"speed": np.zeros(2)}, 80.0)


def test_sign_controller_follows_the_front_axle_station():
    c = sp.SignController([(0.0, 500.0, 80.0), (500.0, 1000.0, 60.0)])
    from truckgym.envs.spec import target_action

    assert np.allclose(c.act(None, {"station": 10.0}), target_action(80.0))
    assert np.allclose(c.act(None, {"station": 700.0}), target_action(60.0))
    with pytest.raises(ValueError, match="segments"):
        sp.SignController([])


def _forward_tmerc(lon, lat, lon0, k0=0.9996, x0=500000.0):
    """Snyder (USGS PP 1395) eqs. 8-9, 8-10 on WGS 84: the forward series, for the round trip."""
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    ep2 = e2 / (1 - e2)
    phi, dl = np.radians(lat), np.radians(lon - lon0)
    n = a / np.sqrt(1 - e2 * np.sin(phi) ** 2)
    t, c, aa = np.tan(phi) ** 2, ep2 * np.cos(phi) ** 2, dl * np.cos(phi)
    m = geo._meridian(phi, a, e2)
    x = (
        k0
        * n
        * (aa + (1 - t + c) * aa**3 / 6 + (5 - 18 * t + t * t + 72 * c - 58 * ep2) * aa**5 / 120)
    )
    y = k0 * (
        m
        + n
        * np.tan(phi)
        * (
            aa**2 / 2
            + (5 - t + 9 * c + 4 * c * c) * aa**4 / 24
            + (61 - 58 * t + t * t + 600 * c - 330 * ep2) * aa**6 / 720
        )
    )
    return x0 + x, y


def test_inverse_transverse_mercator_round_trip():
    fn, why = sp.geo_transform("+proj=utm +zone=50 +datum=WGS84 +units=m")  # 117 E
    assert why == ""
    lon = np.array([117.0, 117.5, 118.2, 116.1])
    lat = np.array([36.0, 30.0, 25.5, 40.0])
    x, y = _forward_tmerc(lon, lat, 117.0)
    lon2, lat2 = fn(x, y)
    assert np.max(np.abs(lon2 - lon)) < 1e-7 and np.max(np.abs(lat2 - lat)) < 1e-7
    # on the central meridian the northing is k0 times the meridian arc
    _, lat3 = fn(np.array([500000.0]), np.array([4000000.0]))
    f = 1 / 298.257223563
    arc = geo._meridian(np.radians(lat3[0]), 6378137.0, f * (2 - f))
    assert abs(0.9996 * arc - 4000000.0) < 1e-3
    assert sp.geo_transform("")[0] is None
    assert "lcc" in sp.geo_transform("+proj=lcc +lat_1=30")[1]


# ----------------------------------------------------------------------------- bad input
def test_bad_input_names_the_argument(tmp_path):
    with pytest.raises(ValueError, match="road file"):
        sp.load_road(tmp_path / "missing.xodr")
    txt = tmp_path / "road.txt"
    txt.write_text("x")
    with pytest.raises(ValueError, match=r"road must be an OpenDRIVE \(.xodr\)"):
        sp.load_road(txt)
    csv_road = tmp_path / "r.csv"
    csv_road.write_text("station,elevation,curvature,superelevation\n0,0,0,0.02\n500,-10,0,0.02\n")
    with pytest.raises(ValueError, match="route only goes with an OpenDRIVE"):
        sp.load_road(csv_road, route="1,2")
    with pytest.raises(ValueError, match="payload"):
        sp.run(csv_road, payload=3.0, out=str(tmp_path / "o"))
    with pytest.raises(ValueError, match="controller"):
        sp.run(csv_road, controller="no_such_controller", out=str(tmp_path / "o"))
    with pytest.raises(ValueError, match="max_iterations"):
        sp.run(
            csv_road,
            controller="cruise:40",
            cross_check="none",
            max_iterations=-1,
            out=str(tmp_path / "o"),
        )


def test_cli_registers_the_command():
    from truckgym.cli import COMMANDS, build_parser

    assert COMMANDS["speed-profile"][0] == "truckgym.eval.speed_profile"
    args = build_parser().parse_args(["speed-profile", "--road", "a.xodr", "--route", "1,2"])
    assert args.road == "a.xodr" and args.route == "1,2" and args.controller == "ppo"


# ----------------------------------------------------------------------------- end to end
def _short_road(path):
    from truckgym.envs.roads import GradeSection, Placement, Road, RoadSpec, curve, tangent

    bend = curve(150.0, 40.0, 60.0, "left")
    rest = 1300.0 - 200.0 - sum(e.length for e in bend)
    spec = RoadSpec(
        horizontal=(tangent(200.0), *bend, tangent(rest)),
        vertical=(GradeSection(200.0, 0.0), GradeSection(900.0, -0.06), GradeSection(200.0, 0.0)),
        design_speed=60.0,
        placement=Placement(
            x=500000.0, y=3000000.0, heading=0.3, geo_reference="+proj=utm +zone=48 +datum=WGS84"
        ),
    )
    Road(spec, np.zeros((2, 2))).to_opendrive(path)
    return path


@pytest.mark.slow
def test_end_to_end_short_road(tmp_path):
    road = _short_road(tmp_path / "short.xodr")
    res = sp.run(
        road,
        vehicle="tractor_semitrailer_6axle",
        controller="model",
        cross_check="cruise:50",
        out=str(tmp_path / "out"),
        max_iterations=2,
        stop_checks=1,
        jobs=2,
    )
    # the CSVs: the columns as documented, numbers everywhere, no NaN
    with open(res["csv"]) as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == sp.STATION_COLUMNS
    assert len(rows) == len(np.arange(0.0, 1300.0 + 1e-9, 10.0))
    for r in rows:
        assert r["binding"] in sp.BINDING and r["sign_binding"] in sp.BINDING
        for k in sp.STATION_COLUMNS:
            if k not in ("binding", "sign_binding"):
                assert np.isfinite(float(r[k])), k
        assert float(r["sign_kmh"]) % 10.0 == 0.0
    with open(res["signs_csv"]) as fh:
        segs = list(csv.DictReader(fh))
    assert tuple(segs[0]) == sp.SEGMENT_COLUMNS
    assert all(float(g["length_m"]) >= 300.0 - 1e-6 for g in segs)
    # the GeoJSON: WGS 84 LineStrings with the advised speed, near 105 E (UTM 48)
    doc = json.loads(res["geojson"].read_text())
    lines = [f for f in doc["features"] if f["geometry"]["type"] == "LineString"]
    assert doc["type"] == "FeatureCollection" and len(lines) == len(segs)
    for f in lines:
        assert f["properties"]["speed_limit_kmh"] in {float(g["sign_kmh"]) for g in segs}
        assert f["properties"]["binding"] in sp.BINDING
        lon, lat = np.array(f["geometry"]["coordinates"]).T
        assert np.all(np.abs(lon - 105.0) < 1.0) and np.all(np.abs(lat - 27.1) < 0.2)
    assert res["figure"].is_file() and res["report"].is_file()
    # the signs obeyed: no brake, stop or stability violation
    assert res["verified"] is True
    v = res["verification"]
    assert v["completed"] and v["max_brake_temperature"] < 260.0 and v["max_ltr"] < 1.0
    assert all(r["stop"] and r["stop"]["margin"] >= 0.0 for r in res["stops"])
