"""Helpers for the environment tests: envs that are always closed, and small test roads."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from truckgym.envs.roads import straight_grade
from truckgym.envs.roads.alignment import GradeSection, arc, clothoid, tangent
from truckgym.envs.roads.spec import CrossSection, RoadSpec, RoughnessSpec


@pytest.fixture
def make():
    """``make(factory, *args, **kwargs)``: build an env; every env is closed after the test."""
    made = []

    def _make(factory, *args, **kwargs):
        env = factory(*args, **kwargs)
        made.append(env)
        return env

    yield _make
    for env in made:
        env.close()


def _straight(length=250.0, road_class="C", adhesion="dry_asphalt", slope=0.0, lead_in=0.0):
    """A straight road: ``length`` m at ``-slope`` (level by default), ``lead_in`` m level."""
    if slope == 0.0:
        return RoadSpec(
            horizontal=(tangent(length),),
            vertical=(GradeSection(length, 0.0),),
            roughness=RoughnessSpec.default(road_class=road_class),
            surface=adhesion,
            name=f"straight level {length:g} m",
        )
    return straight_grade(length, slope, road_class, adhesion, lead_in=lead_in, runout=200.0)


def _circle(radius, spiral, *, adhesion="dry_asphalt", lane_width=3.75, superelevation=0.08):
    """A 60 m tangent, a clothoid of ``spiral`` m into a left arc of ``radius`` m (300 deg)."""
    horizontal = (tangent(60.0), clothoid(spiral, 0.0, 1.0 / radius),
                  arc(radius, deflection_deg=300.0))  # fmt: skip
    total = sum(e.length for e in horizontal)
    xs = CrossSection.default(lane_width=lane_width, crossfall=min(0.02, superelevation),
                              max_superelevation=superelevation)  # fmt: skip
    return RoadSpec(
        horizontal=horizontal,
        vertical=(GradeSection(total, 0.0),),
        design_speed=40.0,
        cross_section=xs,
        roughness=RoughnessSpec.default(road_class=None),
        surface=adhesion,
        name=f"circle R {radius:g} m",
    )


@pytest.fixture
def roads():
    """Road specifications for the tests: ``roads.straight(...)``, ``roads.circle(...)``."""
    return SimpleNamespace(straight=_straight, circle=_circle)
