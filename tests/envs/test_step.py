"""One control step without PyBullet: the sub-steps reduced to a StepSummary, and the driver."""

from __future__ import annotations

import math

import numpy as np
import pytest

from truckgym.envs.observation import RoadTables
from truckgym.envs.roads import Road
from truckgym.envs.step import Driver, StepSummary, reduce_substeps
from truckgym.envs.vehicle.driver import PathFollower, RateLimiter, SpeedController

HZ = 240.0  # [Hz]


def _states(by_hand, n, **series):
    """``n`` stand-in sub-step states; ``series`` gives a field's value per sub-step."""
    return [by_hand.state(**{k: v[i] for k, v in series.items()}) for i in range(n)]


def test_the_summary_reduces_the_sub_steps_at_the_physics_rate(by_hand):
    last = by_hand.summary(lift=3, station=100.0, pedal=0.2, retarder=0.0)
    ltr = np.array([[0.1, 0.2, 0.1], [-0.5, 0.1, 0.0], [0.2, -0.3, 0.4], [0.0, 0.0, 0.1]])
    states = _states(
        by_hand,
        4,
        ltr_axle=ltr,
        ltr=[1.0, 1.0, 0.5, -1.0],
        sideslip=[0.01, -0.03, 0.02, 0.0],
        roll=[0.0, 0.01, -0.04, 0.02],
        accel_lat=[1.0, 2.0, 3.0, 6.0],
        speed=[15.0, 15.1, 15.2, 15.3],
        seat_accel=np.ones((4, 3)),
    )
    s = reduce_substeps(
        states, last, HZ, station=101.5, offset=-0.2, offset_max=0.3, pedal=0.5, retarder=0.25
    )
    assert not s.numerical and s.n == 4 and s.dt == 4 / HZ and s.state is states[-1]
    assert s.ltr_axle.tolist() == [0.5, 0.3, 0.4] and s.ltr_max == 0.5  # largest |LTR|, per axle
    assert s.sideslip == 0.03 and s.roll == 0.04  # largest magnitudes, not the last values
    assert s.accel_lat == pytest.approx(3.0)  # the mean
    assert s.lift == 1  # the run of lifted steps broke at the third; the last one starts anew
    assert s.accel_long == pytest.approx((15.3 - 15.0) / s.dt)  # against the step before
    assert s.distance == 1.5 and s.station == 101.5 and s.offset == -0.2 and s.offset_max == 0.3
    assert s.pedal_rate == pytest.approx(0.3 / s.dt)
    assert s.retarder_rate == pytest.approx(0.25 / s.dt)
    assert s.seat.shape == (4, 3)


def test_a_lift_carries_over_from_the_step_before(by_hand):
    last = by_hand.summary(lift=5)
    s = reduce_substeps(
        _states(by_hand, 3, ltr=[1.0, -1.0, 1.0]),
        last,
        HZ,
        station=100.0,
        offset=0.0,
        offset_max=0.0,
        pedal=0.0,
        retarder=0.0,
    )
    assert s.lift == 8


def test_non_finite_seat_samples_make_the_step_numerical_with_the_last_valid_values(by_hand):
    last = by_hand.summary(station=120.0)
    seat = np.zeros((3, 3))
    seat[1, 2] = math.nan
    s = reduce_substeps(
        _states(by_hand, 3, seat_accel=seat),
        last,
        HZ,
        station=121.0,
        offset=0.0,
        offset_max=0.0,
        pedal=0.0,
        retarder=0.0,
    )
    assert s.numerical and s.n == 3 and s.dt == 3 / HZ
    assert s.station == 120.0 and s.state is last.state  # nothing of the broken step


def test_the_start_summary_and_the_end_of_step_values(by_hand):
    state = by_hand.state(
        ltr_axle=np.array([0.1, -0.2, 0.05]),
        tires={"slip_ratio": np.array([-0.9, -0.6, 0.0, 0.0, -0.1, 0.0])},
        brake_temperature=np.array([20.0, 30.0, 25.0, 80.0, 40.0, 35.0]),
    )
    s = StepSummary.start(state, 22.5, -0.1)
    assert s.n == 0 and s.station == 22.5 and s.offset == -0.1 and s.offset_max == 0.1
    assert s.ltr_max == 0.2 and s.accel_long == s.pedal == s.retarder == s.distance == 0.0
    assert s.brake_temperature == 80.0
    assert s.locked_fraction(0.5) == pytest.approx(2 / 6)  # braking slip beyond 0.5
    with pytest.raises(AttributeError):
        s.station = 1.0  # frozen


def test_the_driver_follows_the_lane_and_asks_the_cruise_controller(by_hand):
    from truckgym.envs.roads import straight_grade

    road = Road.build(straight_grade(400.0, 0.04, None), np.random.default_rng(0))
    tables = RoadTables(road, 0.0)
    drv = Driver(
        PathFollower(road), RateLimiter.for_steering(), SpeedController(), tables, -4.5, 1.0 / 30.0
    )
    drv.reset()
    pos, yaw = road.pose(20.0)
    assert abs(drv.steer_from(pos, yaw, 1.0, 15.0)) < 1e-3  # on the lane centre: straight on
    assert drv.station == pytest.approx(drv.follower.station + 4.5)
    assert abs(drv.offset) < 0.05
    # the grade feed-forward at the front axle's station: on target on the level no braking,
    # 4 % down the endurance brake or the service brake at the same speed
    flat = drv.pedals(15.0, 15.0, 20.0)
    drv.cruise.reset()
    down = drv.pedals(15.0, 15.0, 390.0)
    assert flat[1] + flat[2] == 0.0 < down[1] + down[2] and down[0] == 0.0
