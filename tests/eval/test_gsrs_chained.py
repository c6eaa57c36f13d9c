"""Our drums against the chained GSRS on a JTG multi-segment downgrade: a short real run."""

import math

import numpy as np
import pytest

from truckgym import cli
from truckgym.envs.roads.downgrade import gsrs_segments, jtg_downgrade_sections
from truckgym.eval import gsrs_chained as gc
from truckgym.eval.gsrs import gsrs_profile_temperature


@pytest.fixture(scope="module")
def row():
    return gc.drive(0.04, 60.0, 80.0, 60.0)


def test_the_run_reaches_the_bottom_and_heats_the_drums(row):
    assert row["outcome"] == "bottom" and row["n_sections"] >= 3
    assert row["descent_length_m"] == pytest.approx(60.0 / 0.04, rel=1e-9)
    # drums start at 150 F: a 4 % average at 60 km/h heats them, the hottest above the mean
    assert 150.0 < row["ours_mean_f"] <= row["ours_hottest_f"] < 500.0


def test_the_gsrs_side_is_the_chain_over_the_same_sections(row):
    pairs = [
        (float(g.split(" % x ")[0]) / 100.0, float(g.split(" % x ")[1][:-2]))
        for g in row["sections"].split("; ")
    ]
    assert sum(m for _, m in pairs) == pytest.approx(row["descent_length_m"], abs=2.0)
    segs = gsrs_segments([(g, m) for g, m in pairs])
    mph = 60.0 / 3.6 / gc.MPH
    # the printed sections are rounded (0.01 %, 1 m): the chain over them is within 0.5 F
    assert gsrs_profile_temperature(segs, mph, 80000.0, t0_f=150.0, ambient_f=90.0) == (
        pytest.approx(row["gsrs_f"], abs=0.5)
    )
    assert math.isclose(row["hottest_minus_gsrs_f"], row["ours_hottest_f"] - row["gsrs_f"])


def test_an_average_jtg_cannot_lay_out_is_refused():
    with pytest.raises(ValueError, match="average_grade"):
        jtg_downgrade_sections(0.06, 300.0, 80.0, np.random.default_rng(0))
    with pytest.raises(ValueError, match="speeds"):
        gc.run(speeds=[5.0])
    assert cli.COMMANDS["gsrs-chained"][0] == "truckgym.eval.gsrs_chained"
