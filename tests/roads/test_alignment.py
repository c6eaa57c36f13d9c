"""Horizontal and vertical alignment against closed forms, series and quadrature."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from truckgym.envs.roads.alignment import (
    Element,
    GradeSection,
    HorizontalAlignment,
    VerticalAlignment,
    arc,
    clothoid,
    curve,
    tangent,
)


def _quad_xy(k0: float, k1: float, length: float) -> tuple[float, float]:
    c = (k1 - k0) / length

    def th(u: float) -> float:
        return k0 * u + 0.5 * c * u * u

    opts = {"epsabs": 1e-13, "epsrel": 1e-13, "limit": 200}
    x = quad(lambda u: math.cos(th(u)), 0.0, length, **opts)[0]
    y = quad(lambda u: math.sin(th(u)), 0.0, length, **opts)[0]
    return x, y


def test_clothoid_curvature_is_linear_in_s():
    ha = HorizontalAlignment((clothoid(120.0, 0.0, 1 / 400.0),))
    s = np.linspace(0.0, 120.0, 97)
    k = ha.curvature(s)
    np.testing.assert_allclose(k, s / (120.0 * 400.0), rtol=0, atol=1e-15)
    # heading is the integral of curvature: theta = s^2 / (2 R L)
    np.testing.assert_allclose(ha.heading(s), s**2 / (2 * 400.0 * 120.0), atol=1e-15)


def test_clothoid_endpoint_matches_series():
    # standard clothoid from k = 0: with tau = L / (2R),
    # x = L (1 - tau^2/10 + tau^4/216 - tau^6/9360 + tau^8/685440),
    # y = L (tau/3 - tau^3/42 + tau^5/1320 - tau^7/75600 + tau^9/6894720)
    # (Taylor series of the Fresnel integrals; the next terms are below 1e-11 L for tau < 0.3)
    for r, length in [(500.0, 100.0), (250.0, 70.0), (60.0, 35.0), (2000.0, 150.0)]:
        tau = length / (2 * r)
        x_ser = length * (1 - tau**2 / 10 + tau**4 / 216 - tau**6 / 9360 + tau**8 / 685440)
        y_ser = length * (tau / 3 - tau**3 / 42 + tau**5 / 1320 - tau**7 / 75600 + tau**9 / 6894720)
        x, y, h, k = HorizontalAlignment((clothoid(length, 0.0, 1 / r),)).evaluate(length)
        assert abs(x - x_ser) < 1e-9 and abs(y - y_ser) < 1e-9
        assert h == pytest.approx(tau, abs=1e-15)
        assert k == pytest.approx(1 / r, rel=1e-15)


@pytest.mark.parametrize(
    "k0,k1,length",
    [
        (0.0, 1 / 500, 100.0),  # spiral in
        (-1 / 528, 0.0, 100.0),  # spiral out, right turn
        (1 / 300, 1 / 900, 80.0),  # compound spiral (Fresnel path)
        (1 / 100.0, 1 / 100.5, 150.0),  # nearly circular: Gauss-Legendre path
        (1 / 50.0, -1 / 60.0, 120.0),  # S-shaped spiral through zero curvature
    ],
)
def test_general_clothoid_against_quadrature(k0, k1, length):
    x, y, _, _ = HorizontalAlignment((clothoid(length, k0, k1),)).evaluate(length)
    xq, yq = _quad_xy(k0, k1, length)
    # both are exact to rounding; 1e-9 m leaves room for the Fresnel differences
    assert abs(x - xq) < 1e-9 and abs(y - yq) < 1e-9


def test_arc_closed_form_and_chain_continuity():
    r = 500.0
    elems = (tangent(100.0), arc(r, deflection_deg=30.0, turn="left"), tangent(50.0))
    ha = HorizontalAlignment(elems)
    th = math.radians(30.0)
    x, y, h, _ = ha.evaluate(100.0 + r * th)
    assert x == pytest.approx(100.0 + r * math.sin(th), abs=1e-9)
    assert y == pytest.approx(r * (1 - math.cos(th)), abs=1e-9)
    assert h == pytest.approx(th, abs=1e-14)
    # position and heading continuous across every joint (evaluated from both sides)
    for b in ha.starts[1:]:
        a = np.array(ha.evaluate(b - 1e-7)[:3])
        c = np.array(ha.evaluate(b + 1e-7)[:3])
        assert np.max(np.abs(a - c)) < 1e-6


def test_spiral_curve_is_curvature_continuous_and_turns_the_deflection():
    elems = curve(400.0, 40.0, 90.0, "right")
    assert [e.kind for e in elems] == ["clothoid", "arc", "clothoid"]
    ha = HorizontalAlignment(elems)
    for b in ha.starts[1:]:
        assert ha.curvature(b - 1e-9) == pytest.approx(ha.curvature(b + 1e-9), abs=1e-10)
    assert math.degrees(ha.end_heading) == pytest.approx(-40.0, abs=1e-12)
    assert ha.length == pytest.approx(400.0 * math.radians(40.0) + 90.0, abs=1e-9)


def test_bad_elements_name_the_field():
    with pytest.raises(ValueError, match="length"):
        Element(-1.0)
    with pytest.raises(ValueError, match="k_start"):
        Element(10.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="spiral_length"):
        curve(100.0, 10.0, 50.0)
    with pytest.raises(ValueError, match="turn"):
        arc(100.0, length=10.0, turn="up")
    with pytest.raises(ValueError, match="grade"):
        GradeSection(100.0, -0.15)


def test_vertical_curve_is_a_parabola_and_grade_continuous():
    secs = (GradeSection(500.0, 0.0), GradeSection(1000.0, -0.06), GradeSection(500.0, 0.0))
    lv = (270.0, 180.0)
    va = VerticalAlignment(secs, lv)
    # across the crest the grade falls linearly at A / Lv
    s = np.linspace(500 - 135, 500 + 135, 11)
    np.testing.assert_allclose(va.grade(s), -0.06 * (s - 365.0) / 270.0, atol=1e-15)
    # elevation at the PVI is below the tangents' intersection by A Lv / 8
    assert va.elevation(500.0) == pytest.approx(-0.06 * 270.0 / 8.0, abs=1e-12)
    # the tangents are met again outside the curves: drop = grade * length exactly
    assert va.elevation(2000.0) - va.elevation(0.0) == pytest.approx(-60.0, abs=1e-9)
    fine = np.linspace(0, 2000, 200001)
    g = va.grade(fine)
    assert np.max(np.abs(np.diff(g))) < 1e-5  # continuous (max step = A/Lv * ds)
    # the elevation is the integral of the grade (trapezoid rule, error ~ ds^2)
    z = np.concatenate(([0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(fine))))
    np.testing.assert_allclose(va.elevation(fine), z, atol=1e-9)


def test_overlapping_vertical_curves_are_refused():
    secs = (GradeSection(100.0, 0.0), GradeSection(100.0, -0.1), GradeSection(100.0, 0.0))
    with pytest.raises(ValueError, match="overlap"):
        VerticalAlignment(secs, (150.0, 150.0))
