"""The evaluator's criteria: each fails at its limit and not below, owns its end reasons, and
the binding criterion is the one with the lowest maximum slope."""

import math

import pytest

from truckgym.eval.criteria import (
    CRITERIA,
    binding,
    check_criteria,
    default_limits,
    judge,
    worst,
)
from truckgym.eval.tables import MaxSlope


def _run(**kw):
    base = {
        "reason": "emergency_stop",
        "speed_kmh": 60.0,
        "a_v": 0.5,
        "max_brake_temperature_c": 200.0,
        "max_speed_kmh": 62.0,
        "max_ltr": 0.3,
        "stop_overrun_m": -20.0,
        "sight_distance_m": 100.0,
    }
    return base | kw


def test_a_clean_run_passes_every_criterion_with_its_margin():
    v = judge(_run())
    assert tuple(v) == CRITERIA and all(x.ok and x.valid for x in v.values())
    assert v["comfort"].margin == pytest.approx(1.5)  # 2.0 - 0.5 m/s^2
    assert v["brake"].margin == pytest.approx(60.0)  # 260 - 200 C
    assert v["runaway"].margin == pytest.approx(8.0)  # 10 - 2 km/h
    assert v["stop"].margin == pytest.approx(20.0) and v["stop"].value == pytest.approx(80.0)
    assert v["stability"].margin == pytest.approx(0.7)


@pytest.mark.parametrize(
    ("criterion", "key", "at_limit", "below"),
    [
        ("comfort", "a_v", 2.0, 1.999),
        ("brake", "max_brake_temperature_c", 260.0, 259.9),
        ("stability", "max_ltr", 1.0, 0.999),
    ],
)
def test_each_fails_at_its_limit_and_passes_just_below(criterion, key, at_limit, below):
    assert not judge(_run(**{key: at_limit}))[criterion].ok
    assert judge(_run(**{key: below}))[criterion].ok


def test_the_speed_hold_and_the_stop_limits():
    lim = default_limits()
    assert judge(_run(max_speed_kmh=60.0 + lim.speed_hold))["runaway"].ok
    assert not judge(_run(max_speed_kmh=60.1 + lim.speed_hold))["runaway"].ok
    assert judge(_run(stop_overrun_m=0.0))["stop"].ok
    over = judge(_run(stop_overrun_m=3.0))["stop"]
    assert not over.ok and over.margin == pytest.approx(-3.0)


@pytest.mark.parametrize(
    ("reason", "owner"),
    [
        ("brake_failure", "brake"),
        ("runaway", "runaway"),
        ("rollover", "stability"),
        ("lane_departure", "stability"),
    ],
)
def test_an_env_failure_fails_the_criterion_that_owns_it(reason, owner):
    v = judge(_run(reason=reason, stop_overrun_m=math.nan, sight_distance_m=math.nan))
    assert not v[owner].ok and v[owner].why == reason
    others = [c for c in CRITERIA if c not in (owner, "stop")]
    assert all(v[c].ok for c in others)
    assert not v["stop"].ok  # the run never reached the stop


def test_a_numerical_end_is_invalid_not_a_criterion():
    v = judge(_run(reason="numerical"))
    assert all(not x.ok and not x.valid and x.why == "numerical" for x in v.values())


def test_the_stop_criterion_needs_a_stop():
    with pytest.raises(ValueError, match="stop"):
        judge(_run(stop_overrun_m=math.nan, sight_distance_m=math.nan, reason="end"))
    assert tuple(judge(_run(reason="end"), criteria="comfort,brake")) == ("comfort", "brake")


@pytest.mark.parametrize("bad", ["comfort,speed", "", [], ["brake", "brake"], 3])
def test_bad_criteria_name_the_argument(bad):
    with pytest.raises(ValueError, match="criteria"):
        check_criteria(bad)


def test_worst_keeps_the_failing_seed():
    a, b = judge(_run())["brake"], judge(_run(max_brake_temperature_c=300.0))["brake"]
    assert worst([a, b]) is b and worst([a]) is a
    c = judge(_run(max_brake_temperature_c=250.0))["brake"]
    assert worst([a, c]).margin == pytest.approx(10.0)
    with pytest.raises(ValueError):
        worst([])


def test_binding_is_the_lowest_maximum_slope():
    ms = {"comfort": MaxSlope(10, ">="), "brake": MaxSlope(6, "="), "stop": MaxSlope(8, "=")}
    assert binding(ms) == ("brake",)
    assert binding({**ms, "stop": MaxSlope(6, "=")}) == ("brake", "stop")
    assert binding({**ms, "stop": MaxSlope(6, "<")}) == ("stop",)  # not even 6 % passed
    assert binding({"comfort": MaxSlope(10, ">="), "brake": MaxSlope(10, ">=")}) == ()
