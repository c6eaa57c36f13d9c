"""truckgym slope-table: one real cell end to end (fast), --quick end to end (slow), the report
from synthetic cells, and bad input naming the argument."""

from __future__ import annotations

import csv
import itertools
import math

import pytest
from PIL import Image

from truckgym import cli
from truckgym.envs.episode import REASONS
from truckgym.eval import slope_table as st
from truckgym.eval import tables
from truckgym.eval.criteria import COMPLETED, CRITERIA
from truckgym.eval.sweep import SweepConfig


def _check_outputs(res, n_cells):
    with open(res["csv"], newline="") as fh:
        reader = csv.DictReader(fh)
        assert tuple(reader.fieldnames) == st.CELL_COLUMNS
        rows = list(reader)
    assert len(rows) == n_cells
    for r in rows:
        assert r["outcome"] in ("completed", "failed")
        assert r["reason"] in (*REASONS, "timeout")
        assert (r["outcome"] == "completed") == (r["reason"] in COMPLETED)
        # every failure of a run is some criterion's
        if r["outcome"] == "failed" and r["reason"] not in ("numerical", "timeout"):
            assert r["failed_criteria"]
        assert float(r["a_v"]) > 0.0 and math.isfinite(float(r["max_ltr"]))
    with open(res["runs_csv"], newline="") as fh:
        assert tuple(csv.DictReader(fh).fieldnames) == st.RUN_COLUMNS
    for path in res["figures"].values():
        with Image.open(path) as im:
            assert im.format == "PNG" and im.size[0] > 300
    return rows


@pytest.fixture(scope="module")
def one_cell(tmp_path_factory):
    out = tmp_path_factory.mktemp("one_cell")
    return st.run(out=str(out), slopes=[6.0], speeds=[100.0], jobs=1)


def test_one_cell_end_to_end(one_cell):
    rows = _check_outputs(one_cell, 1)
    r = rows[0]
    assert (float(r["slope_pct"]), float(r["speed_kmh"])) == (6.0, 100.0)
    assert r["tire_model"] == "lugre" and r["roughness_class"] == "B"
    # the seed paper's kind of truck by default, at rated payload
    assert r["vehicle"] == "rigid_6x4_exhaust" and float(r["payload"]) == 1.0
    # the automatic gear choice by default; the gear it holds down the descent
    assert r["gear"] == "auto" and 1.0 <= float(r["descent_gear"]) <= 12.0
    # the cruise holds the cell's speed on the descent
    assert float(r["mean_downhill_speed_kmh"]) == pytest.approx(100.0, abs=3.0)


def test_the_report_quotes_the_data_with_sources(one_cell):
    text = one_cell["report"].read_text()
    for table in ("table2", "table3", "table4"):
        assert tables.paper_tables()[table]["source"] in text
        assert f"`assets/eval/paper_tables.toml` [{table}]" in text
    assert tables.jtg_limits()[1] in text and "`assets/roads/jtg_d20.toml` [max_grade]" in text
    assert "**Rule.**" in text and "extremely uncomfortable" in text
    # the paper's Table 2 as printed, and its Table 4 / JTG beside ours
    assert "| 2 | ✓ | ✓ | 0.29 | 0.62 | 1.61 |" in text
    assert "| 100 | 4 | 4 | 3 | 3 |" in text  # JTG, paper Table 3, Table 4, rule on Table 2
    for name in ("a_v_heatmap.png", "max_slope.png"):
        assert f"({name})" in text


def _fake_rows(cfg):
    rows = []
    for s in cfg.slopes:
        for v in cfg.speeds:
            fail = s >= 8 and v >= 80
            rows.append(
                {
                    "slope_pct": s,
                    "speed_kmh": v,
                    "outcome": "failed" if fail else "completed",
                    "reason": "brake_failure" if fail else "end",
                    "n_seeds": 1,
                    "n_failed": int(fail),
                    "a_v": 0.005 * v,
                    "max_ltr": 0.1,
                    "max_sideslip_deg": 0.5,
                    "max_brake_temperature_c": 20 + 40 * s,
                    "mean_downhill_speed_kmh": v,
                }
            )
    return rows


def test_report_and_figures_from_synthetic_cells(tmp_path):
    cfg = SweepConfig(slopes=(2.0, 4.0, 6.0, 8.0, 10.0), speeds=(20.0, 40.0, 60.0, 80.0, 100.0))
    rows = _fake_rows(cfg)
    rule = tables.SlopeRule.named(0.45)
    ms = st.derive_max_slopes(rows, rule)
    assert ms[100.0].text() == "< 2"  # a_v 0.5 is above the limit everywhere
    assert ms[80.0].text() == "6" and ms[60.0].text() == "≥ 10"
    figs = {
        "a_v": st.heatmap(tmp_path / "h.png", rows, cfg, "a_v", "t", "a_v", comfort=True),
        "max": st.plot_max_slope(tmp_path / "m.png", rows, cfg, rule),
    }
    text = st.write_report(
        tmp_path / "r.md", rows, cfg, rule, 12.0, "1 local process(es)", figs
    ).read_text()
    assert "✗ brake_failure" in text and "brake_failure 4" in text
    # 80 km/h: ours 6 against JTG's 5 and the paper's 4; the paper's 0.62 at 2 % is above 0.45
    assert "| 80 | 5 | 5 | 4 | < 2 | 6 | < 2 | +1 | +2 |" in text
    assert "Agreement: the outcome (failed or completed) agrees in" in text


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"slopes": [15.0]}, "slopes"),
        ({"slopes": []}, "slopes"),
        ({"slopes": [4.0, 4.0]}, "slopes"),
        ({"speeds": [5.0]}, "speeds"),
        ({"speeds": ["fast"]}, "speeds"),
        ({"roughness_class": "Z"}, "roughness_class"),
        ({"adhesion": "lava"}, "adhesion"),
        ({"adhesion": 2.0}, "adhesion"),
        ({"tire_model": "slick"}, "tire_model"),
        ({"vehicle": "rigid_8x4"}, "vehicle"),
        ({"payload": 1.6}, "payload"),
        ({"payload": float("nan")}, "payload"),
        ({"seeds": 0}, "seeds"),
        ({"seed": -1}, "seed"),
        ({"control_hz": 7.0}, "control_hz"),
        ({"comfort_limit": "meh"}, "comfort_limit"),
        ({"backend": "spark"}, "backend"),
        ({"jobs": 0}, "jobs"),
        ({"address": "auto"}, "address"),
        ({"quick": "yes"}, "quick"),
        ({"criteria": "comfort,speed"}, "criteria"),
        ({"criteria": ""}, "criteria"),
        ({"anti_lock": "yes"}, "anti_lock"),
        ({"descent_length": 100.0}, "descent_length"),
        ({"height_difference": -5.0}, "height_difference"),
        ({"height_difference": 2000.0, "slopes": [2.0]}, "height_difference"),
        ({"descent_length": 3000.0, "height_difference": 300.0}, "descent_length or height"),
        ({"long_downgrade": 300.0}, "long_downgrade"),
        ({"gear": "top"}, "gear"),
    ],
)
def test_bad_input_names_the_argument(tmp_path, kwargs, name):
    with pytest.raises(ValueError, match=name):
        st.run(out=str(tmp_path), **kwargs)


def test_out_must_be_a_directory(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ValueError, match="out must be a directory"):
        st.run(out=str(f), slopes=[2.0], speeds=[100.0])


def test_the_cli_wires_the_commands():
    assert cli.COMMANDS["slope-table"][0] == "truckgym.eval.slope_table"
    assert cli.COMMANDS["paper"][0] == "truckgym.eval.paper"
    assert cli.COMMANDS["learnt-limits"][0] == "truckgym.eval.learnt_limits"
    args = cli.build_parser().parse_args(
        [
            "slope-table",
            "--quick",
            "--jobs",
            "2",
            "--roughness-class",
            "smooth",
            "--adhesion",
            "0.8",
        ]
    )
    assert args.quick and args.jobs == 2 and args.backend == "local"
    cfg = st.make_config(
        args.quick, args.slopes, args.speeds, roughness_class="smooth", adhesion="0.8"
    )
    assert cfg.slopes == st.QUICK_SLOPES and cfg.speeds == st.QUICK_SPEEDS
    assert cfg.roughness_class is None and cfg.adhesion == 0.8


def test_the_gear_choice_reaches_every_cell(tmp_path, monkeypatch):
    args = cli.build_parser().parse_args(["slope-table", "--gear", "low"])
    assert args.gear == "low"
    assert cli.build_parser().parse_args(["slope-table"]).gear == "auto"
    seen = []

    def stop_at_the_tasks(fn, tasks, **kw):
        seen.extend(tasks)
        raise RuntimeError("the tasks are built")

    monkeypatch.setattr(st, "run_tasks", stop_at_the_tasks)
    with pytest.raises(RuntimeError, match="the tasks are built"):
        st.run(out=str(tmp_path), slopes=[6.0, 8.0], speeds=[60.0], gear="low", jobs=1)
    assert len(seen) == 2 and {t.gear for t in seen} == {"low"}
    with pytest.raises(ValueError, match="gear must be one of"):
        st.CellRun(**{**seen[0].__dict__, "gear": "top"})


def test_the_cell_names_the_criterion_that_fails(one_cell):
    r = one_cell["rows"][0]
    for c in CRITERIA:
        assert isinstance(r[f"{c}_ok"], bool) and math.isfinite(r[f"{c}_margin"])
    assert r["failed_criteria"] == ";".join(c for c in CRITERIA if not r[f"{c}_ok"])
    # the emergency stop ran near the bottom, from the cell's speed, against JTG's distance
    assert r["reason"] == "emergency_stop"
    assert r["stop_initial_speed_kmh"] == pytest.approx(100.0, abs=5.0)
    assert r["stop_overrun_m"] == pytest.approx(r["stop_total_distance_m"] - r["sight_distance_m"])
    text = one_cell["report"].read_text()
    assert "## Criteria: which one binds" in text and "GSRS's weight-specific speed" in text
    assert "criteria_map.png" in str(one_cell["figures"]["criteria map"])


@pytest.mark.slow
def test_quick_end_to_end_through_the_cli(tmp_path, monkeypatch):
    """The README's main job, ``slope-table --quick``, through the CLI: the paper road and the
    300 m long downgrade, each judged by every criterion; failures occur and each names its
    criterion; at a fixed speed the hottest drum rises with grade at the fixed height
    difference.

    On sub-grids of the quick grids (the corners of the paper road's, three grades of the long
    downgrade's at 60 km/h): the same code path, a seventh of the simulated driving (the whole
    quick grid is about 400 CPU seconds, a third of the suite's budget; its figures are in
    docs/eval.md). The grids are read when the run starts, so patching them here changes only
    which cells run."""
    monkeypatch.setattr(st, "QUICK_SLOPES", (2.0, 10.0))
    monkeypatch.setattr(st, "QUICK_SPEEDS", (60.0, 100.0))
    monkeypatch.setattr(st, "QUICK_LONG_SLOPES", (6.0, 8.0, 10.0))
    monkeypatch.setattr(st, "QUICK_LONG_SPEEDS", (60.0,))
    out = tmp_path / "quick"
    assert cli.main(["slope-table", "--quick", "--out", str(out), "--jobs", "2", "-q"]) == 0
    for sub, slopes, speeds in (
        (out, st.QUICK_SLOPES, st.QUICK_SPEEDS),
        (out / "long-downgrade", st.QUICK_LONG_SLOPES, st.QUICK_LONG_SPEEDS),
    ):
        res = {
            "csv": sub / "slope_table.csv",
            "runs_csv": sub / "slope_table_runs.csv",
            "figures": {
                k: sub / k
                for k in (
                    "a_v_heatmap.png",
                    "max_slope.png",
                    "brake_temperature_heatmap.png",
                    "criteria_map.png",
                )
            },
        }
        rows = _check_outputs(res, len(slopes) * len(speeds))
        cells = {(float(r["slope_pct"]), float(r["speed_kmh"])) for r in rows}
        assert cells == {(s, v) for s in slopes for v in speeds}
        text = (sub / "report.md").read_text()
        assert "## Maximum slope per speed" in text and "## Criteria: which one binds" in text
    long_rows = _check_outputs(
        {
            "csv": out / "long-downgrade" / "slope_table.csv",
            "runs_csv": out / "long-downgrade" / "slope_table_runs.csv",
            "figures": {},
        },
        len(st.QUICK_LONG_SLOPES) * len(st.QUICK_LONG_SPEEDS),
    )
    assert any(r["failed_criteria"] for r in long_rows)  # the grade matters
    for v in st.QUICK_LONG_SPEEDS:
        temps = [
            float(r["max_brake_temperature_c"])
            for r in sorted(
                (r for r in long_rows if float(r["speed_kmh"]) == v),
                key=lambda r: float(r["slope_pct"]),
            )
        ]
        assert all(b > a for a, b in itertools.pairwise(temps)), (v, temps)
