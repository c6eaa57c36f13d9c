"""Reference data and the derivation rule: the paper's tables and JTG's limits as data."""

from __future__ import annotations

import pytest

from truckgym.assets import load_toml
from truckgym.eval import tables
from truckgym.eval.slope_table import COMFORTABLE, DEFAULT_COMFORT_LIMIT, paper_max_slopes


def test_paper_tables_have_sources_and_the_printed_shape():
    t = tables.paper_tables()
    for name in ("table1", "table2", "table2_text", "table3", "table4", "section5_1"):
        assert t[name]["source"].startswith("seed paper")
    t2 = t["table2"]
    assert len(t2["cells"]) == len(t2["slope_pct"]) == 9
    assert tables.paper_table2_cell(10, 20) == "fail"
    assert tables.paper_table2_cell(2, 100) == pytest.approx(1.61)
    assert tables.paper_table2_cell(2, 30) is None  # not a column of Table 2
    assert tables.paper_table2_text(4, 90) == pytest.approx(2.35)
    assert "assets/eval/paper_tables.toml" in tables.source_note("table4")


def test_jtg_limits_come_from_the_roads_asset_and_match_the_papers_table3():
    rows, source = tables.jtg_limits()
    doc = load_toml("roads/jtg_d20.toml")
    assert [r.design_speed for r in rows] == [float(v) for v in doc["design_speed"]["value"]]
    assert source == doc["max_grade"]["source"]
    t3 = tables.paper_tables()["table3"]
    assert [r.max_grade_pct for r in rows] == [float(x) for x in t3["max_slope_pct"]]


def test_max_slope_is_monotone_and_keeps_its_bound():
    m = tables.max_slope([2, 3, 4, 5], [True, True, False, True])
    assert (m.value, m.bound, m.text()) == (3.0, "=", "3")  # 5 % is not reached past 4 %
    m = tables.max_slope([4, 2, 3], [True, True, True])
    assert (m.value, m.bound, m.text()) == (4.0, ">=", "≥ 4")
    m = tables.max_slope([2, 3], [False, True])
    assert (m.value, m.bound, m.text()) == (2.0, "<", "< 2")
    assert tables.MaxSlope(6.0, "=").minus(5.0) == "+1"
    assert tables.MaxSlope(10.0, ">=").minus(7.0) == "≥ +3"
    assert tables.MaxSlope(6.0, "=").minus_limit(tables.MaxSlope(8.0, ">=")) == "≤ -2"
    assert tables.MaxSlope(10.0, ">=").minus_limit(tables.MaxSlope(10.0, ">=")) == "?"
    with pytest.raises(ValueError, match="bound"):
        tables.MaxSlope(3.0, "~")


def test_the_rule_on_the_papers_table2_reproduces_table4_except_at_40_kmh():
    derived = paper_max_slopes(tables.SlopeRule.named(DEFAULT_COMFORT_LIMIT))
    t4 = tables.paper_tables()["table4"]
    printed = dict(zip(t4["design_speed_kmh"], t4["max_slope_pct"], strict=True))
    assert {v: m.value for v, m in derived.items()} == {100: 3, 80: 4, 60: 6, 40: 9, 20: 9}
    assert all(derived[v].value == printed[v] for v in (100, 80, 60, 20))
    assert printed[40] == 7  # the paper's Table 4 is stricter than its own Table 2 at 40 km/h
    comfortable = paper_max_slopes(tables.SlopeRule.named(COMFORTABLE))
    assert comfortable[60].value == 5 and comfortable[80].bound == "<"


def test_comfort_limits_are_named_reactions_or_numbers():
    x, text = tables.comfort_threshold("a little uncomfortable")
    assert x == pytest.approx(0.315) and "ISO 2631-1" in text
    assert tables.comfort_threshold(1.0)[0] == 1.0
    for bad in ("meh", -1.0, float("nan"), "not uncomfortable"):
        with pytest.raises(ValueError, match="comfort_limit"):
            tables.comfort_threshold(bad)
    rule = tables.SlopeRule.named(0.5)
    assert rule.allowed(True, 0.4) and not rule.allowed(True, 0.6) and not rule.allowed(False, 0.1)
    assert rule.allowed_paper("ok") and not rule.allowed_paper("fail")
    assert not tables.SlopeRule.named(0.2).allowed_paper("ok")
