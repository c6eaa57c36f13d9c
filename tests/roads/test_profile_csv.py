"""Design-profile tables: the documented example file, and the errors naming row and column."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from truckgym.envs.roads import GradeSection, Road, RoadSpec, RoughnessSpec, curve, tangent
from truckgym.envs.roads.profile_csv import profile_csv_spec, read_profile_csv

EXAMPLE = Path(__file__).resolve().parents[2] / "docs" / "examples" / "road_profile.csv"


def _source() -> Road:
    """The synthetic road the example file was sampled from (its header says so)."""
    h = (
        tangent(200.0),
        *curve(400.0, 30.0, 80.0, "left"),
        tangent(250.0),
        *curve(600.0, 20.0, 80.0, "right"),
        tangent(200.0),
    )
    length = sum(e.length for e in h)
    v = (GradeSection(250.0, 0.0), GradeSection(600.0, -0.05), GradeSection(length - 850.0, -0.02))
    spec = RoadSpec(horizontal=h, vertical=v, roughness=RoughnessSpec.default(road_class=None))
    return Road.build(spec, np.random.default_rng(0))


def test_the_example_file_gives_the_road_it_was_sampled_from():
    t = read_profile_csv(EXAMPLE)
    road = Road.from_profile_csv(EXAMPLE, road_class=None)
    src = _source()
    assert road.length == pytest.approx(t["station"][-1] - t["station"][0])
    rows = t["station"] - t["station"][0]
    assert np.allclose(road.curvature(rows), t["curvature"], atol=1e-12)
    assert np.allclose(road.cross_slope(rows), t["superelevation"], atol=1e-12)
    assert np.max(np.abs(road.elevation(rows) + t["elevation"][0] - t["elevation"])) < 2e-3
    s = np.linspace(0.0, road.length, 4001)
    x0, y0, z0 = src.centreline(s)
    x1, y1, z1 = road.centreline(s)
    assert np.max(np.hypot(x1 - x0, y1 - y0)) < 0.01  # [m], the table's 9 digits of curvature
    assert np.max(np.abs(z1 - z0)) < 2e-3  # [m], the table's 0.1 mm elevations
    assert road.spec.cross_section.lane_width == 3.75


def test_a_repeated_station_is_a_curvature_jump(tmp_path):
    p = tmp_path / "p.csv"
    p.write_text(
        "station,elevation,curvature,superelevation\n0,10,0,0.02\n100,10,0,0.02\n"
        "100,10,0.004,-0.04\n200,10,0.004,-0.04\n"
    )
    road = Road.from_profile_csv(p, road_class=None, design_speed=60.0)
    assert road.curvature(50.0) == 0.0 and road.curvature(150.0) == pytest.approx(0.004)
    assert road.alignment.end_heading == pytest.approx(0.4)
    assert road.cross_slope(150.0) == pytest.approx(-0.04)


@pytest.mark.parametrize(
    ("text", "msg"),
    [
        (
            "station,elevation,curvature\n0,1,0\n1,1,0\n",
            r"columns \['superelevation'\] are missing",
        ),
        (
            "station,elevation,curvature,superelevation,grade\n0,1,0,0,0\n1,1,0,0,0\n",
            r"unknown columns \['grade'\]",
        ),
        (
            "station,elevation,curvature,superelevation\n0,1,0,0\n10,x,0,0\n",
            r"row 3 column elevation: must be a number",
        ),
        (
            "station,elevation,curvature,superelevation\n0,1,0,0\n10,1,0,0\n5,1,0,0\n",
            r"row 4 column station: must not decrease",
        ),
        (
            "station,elevation,curvature,superelevation\n0,1,0,0\n10,1,0.5,0\n",
            r"row 3 column curvature: curvature 0.5",
        ),
        ("station,elevation,curvature,superelevation\n0,1,0,0\n10,1,0\n", r"row 3: 3 fields"),
    ],
)
def test_errors_name_the_row_and_column(tmp_path, text, msg):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(ValueError, match=msg):
        profile_csv_spec(p)
