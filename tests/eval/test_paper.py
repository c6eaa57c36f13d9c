"""truckgym paper: comfort (5.1), safety (6) and the model check (Table 1) in short modes, each
report quoting the paper's values with their sources (the runs themselves: test_runs.py)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from truckgym import cli
from truckgym.eval import comfort, model_check, paper, safety, tables
from truckgym.eval.runs import paper_sections


def test_paper_sections_follow_the_road_preset():
    s = paper_sections()
    assert s["s_curve"] == (160.0, 1260.0) and s["descent"] == (1420.0, 3420.0)


def test_comfort_short_mode(tmp_path):
    res = comfort.run(out=str(tmp_path), speeds=[100.0], classes=["B"], jobs=1)
    with open(res["csv"], newline="") as fh:
        reader = csv.DictReader(fh)
        assert tuple(reader.fieldnames) == comfort.COLUMNS
        rows = list(reader)
    assert len(rows) == 1 and rows[0]["paper_a_w"] == "1.345"
    assert (rows[0]["vehicle"], rows[0]["payload"]) == ("rigid_6x4_exhaust", "1")  # the default
    text = res["report"].read_text()
    assert tables.source_note("section5_1") in text
    assert "truck `rigid_6x4_exhaust` (25.0 t at payload 1, exhaust endurance brake)" in text
    assert "| 1.345 | 122.6 |" in text  # the paper's a_w and L_aw at 100 km/h, class B
    for p in res["figures"].values():
        assert p.is_file()
    with pytest.raises(ValueError, match="classes"):
        comfort.run(out=str(tmp_path), classes=["Q"])
    with pytest.raises(ValueError, match="speeds"):
        comfort.run(out=str(tmp_path), speeds=[0.0])


def test_model_check_short_mode(tmp_path):
    res = model_check.run(out=str(tmp_path), seeds=1, duration=20.0, jobs=1)
    assert len(res["rows"]) == 6 and len(res["summary"]) == 6
    t1 = tables.paper_tables()["table1"]
    for s, sim, exp in zip(
        res["summary"], t1["max_velocity_sim_mm_s"], t1["max_velocity_exp_mm_s"], strict=True
    ):
        assert s["paper_sim_mm_s"] == sim and s["paper_exp_mm_s"] == exp
        assert 1.0 < s["max_velocity_mm_s"] < 1000.0
        assert model_check.BAND[0] <= s["frequency_hz"] <= model_check.BAND[1]
    assert {(r["vehicle"], r["payload"]) for r in res["rows"]} == {("rigid_6x4_exhaust", 1.0)}
    text = res["report"].read_text()
    assert tables.source_note("table1") in text and "| front lateral | 36.33 | 36.41 |" in text
    assert "truck `rigid_6x4_exhaust` (25.0 t at payload 1" in text
    with pytest.raises(ValueError, match="duration"):
        model_check.run(out=str(tmp_path), duration=5.0)


def test_analyse_finds_a_known_frequency():
    fs = 240.0
    t = np.arange(0, 40.0, 1 / fs)
    x = 0.05 * np.sin(2 * np.pi * 2.5 * t) + 0.3  # 50 mm/s at 2.5 Hz on a drift
    vmax, f, _, _ = model_check.analyse(x, fs, round(5 * fs), round(model_check.TAIL * fs))
    assert f == pytest.approx(2.5, abs=0.1) and vmax == pytest.approx(0.05, rel=0.05)


def test_paper_command_parses_its_experiments():
    parser = cli.build_parser()
    args = parser.parse_args(["paper", "comfort", "--speeds", "40", "60", "--classes", "C"])
    assert args.experiment == "comfort" and args.speeds == [40.0, 60.0] and args.classes == ["C"]
    args = parser.parse_args(["paper", "all", "--out", "x", "--jobs", "2"])
    assert args.experiment == "all" and args.jobs == 2
    with pytest.raises(ValueError, match="experiment"):
        paper.run("table9")


@pytest.mark.slow
def test_safety_short_mode(tmp_path):
    res = safety.run(
        out=str(tmp_path), speeds=[60.0, 100.0], slopes=[6.0], slope_speed=100.0, jobs=2
    )
    rows = res["rows"]
    # 2 speed runs x 1 window + 1 slope run x 2 windows, 6 wheels each
    assert len(rows) == 4 * 6
    with open(res["csv"], newline="") as fh:
        assert tuple(csv.DictReader(fh).fieldnames) == safety.COLUMNS
    fz = {r["wheel"]: r["fz_rms"] for r in rows if r["sweep"] == "speed" and r["speed_kmh"] == 60}
    assert 25.0 < fz["L1"] < 45.0 and 35.0 < fz["L3"] < 55.0  # [kN] static loads 34 / 44 kN
    fy = {
        v: np.mean([r["fy_rms"] for r in rows if r["sweep"] == "speed" and r["speed_kmh"] == v])
        for v in (60.0, 100.0)
    }
    assert fy[100.0] > fy[60.0]  # the paper's 6.1: speed drives the lateral force
    text = res["report"].read_text()
    assert safety.PAPER_STATEMENTS["speed"] in text and "| L1 | R1 | L2 | R2 | L3 | R3 |" in text
