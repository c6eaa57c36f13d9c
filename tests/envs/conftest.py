"""Helpers for the environment tests: envs that are always closed, and small test roads."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from truckgym.envs.roads import straight_grade
from truckgym.envs.roads.alignment import GradeSection, arc, clothoid, tangent
from truckgym.envs.roads.spec import CrossSection, RoadSpec, RoughnessSpec
from truckgym.envs.step import StepSummary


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
    horizontal = (
        tangent(60.0),
        clothoid(spiral, 0.0, 1.0 / radius),
        arc(radius, deflection_deg=300.0),
    )
    total = sum(e.length for e in horizontal)
    xs = CrossSection.default(
        lane_width=lane_width,
        crossfall=min(0.02, superelevation),
        max_superelevation=superelevation,
    )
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


def vehicle_state(**overrides):
    """A stand-in for a ``VehicleState`` (the fields the step's consumers read; SI units): a
    6-wheel truck rolling at 15 m/s, cold brakes, nothing lifted."""
    tires = {"slip_ratio": np.zeros(6), "theta": np.ones(6)}
    tires.update(overrides.pop("tires", {}))
    fields = {
        "speed": 15.0,
        "position": np.array([0.0, 0.0, 0.0]),
        "yaw": 0.0,
        "pitch": 0.0,
        "roll": 0.0,
        "sideslip": 0.0,
        "accel_lat": 0.0,
        "ltr": 0.0,
        "ltr_axle": np.zeros(3),
        "seat_accel": np.zeros(3),
        "brake_temperature": np.full(6, 20.0),
        "brake_failed": False,
        "gear": 10,
        "engine_speed": 150.0,
        "retarder_power": 0.0,
        "tires": SimpleNamespace(**tires),
    }
    fields.update(overrides)
    return SimpleNamespace(**fields)


def step_summary(state=None, **overrides) -> StepSummary:
    """A control step built by hand: 0.1 s (24 sub-steps at 240 Hz) of 1.5 m at the stand-in
    state, small maxima; ``overrides`` replace fields."""
    fields = {
        "n": 24,
        "dt": 0.1,
        "numerical": False,
        "state": vehicle_state() if state is None else state,
        "seat": np.zeros((24, 3)),
        "ltr_axle": np.array([0.1, 0.05, 0.05]),
        "lift": 0,
        "sideslip": 0.005,
        "roll": 0.01,
        "accel_long": 0.0,
        "accel_lat": 0.0,
        "distance": 1.5,
        "station": 100.0,
        "offset": 0.1,
        "offset_max": 0.1,
        "pedal": 0.0,
        "retarder": 0.0,
        "pedal_rate": 0.0,
        "retarder_rate": 0.0,
    }
    fields.update(overrides)
    return StepSummary(**fields)


@pytest.fixture
def by_hand():
    """``by_hand.summary(state=None, **fields)``: a :class:`StepSummary` built by hand
    (:func:`step_summary`); ``by_hand.state(**fields)``: a stand-in vehicle state."""
    return SimpleNamespace(summary=step_summary, state=vehicle_state)
