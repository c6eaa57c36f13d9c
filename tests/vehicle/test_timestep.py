"""Time-step convergence at the default physics step (the study in docs/vehicle.md)."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from truckgym.envs.metrics.iso2631 import ComfortMeter
from truckgym.envs.roads import Road, paper_road, straight_grade
from truckgym.envs.vehicle.driver import PathFollower, SpeedController
from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.truck import DEFAULT_PHYSICS_HZ
from truckgym.envs.vehicle.vehicle import Controls, Vehicle


def _client():
    cid = pb.connect(pb.DIRECT)
    pb.setGravity(0, 0, -9.81, physicsClientId=cid)
    return cid


def _braking_distance(hz: float) -> float:
    cid = _client()
    try:
        veh = Vehicle(cid, PlaneGround(), dt=1.0 / hz)
        veh.reset([0.0, 0.0, 0.0], 0.0, 60 / 3.6)
        x0 = veh.truck.base_state()[0][0]
        for _ in range(round(30 * hz)):
            s = veh.step(Controls(brake=1.0, neutral=True))
            if s.speed < 0.05:
                break
        return float(s.position[0] - x0)
    finally:
        pb.disconnect(physicsClientId=cid)


def _drive(hz: float, road: Road, v_kmh: float, seconds: float, s0: float):
    """Driver and cruise control at v_kmh: (seat a_v [m/s^2], peak quasi-static axle |LTR|,
    peak instantaneous axle |LTR|).

    Quasi-static: the 0.1 s moving mean, shorter than the roll mode (~1 s) and as long as a
    wheel-hop period (~10 Hz). The instantaneous tire-load LTR carries the road's broadband
    excitation, and the maximum over the samples of such a signal keeps rising as the step
    shrinks (more, and higher-frequency, samples: 0.131 / 0.138 / 0.145 at 300 / 600 / 1200
    Hz), while the peak of its 0.1 s mean converges (0.1024 / 0.1037 / 0.1044,
    docs/vehicle.md): rollover needs the load transfer sustained, so the quasi-static peak is
    the one compared."""
    cid = _client()
    try:
        veh = Vehicle(cid, road, dt=1.0 / hz)
        driver, cruise, meter = PathFollower(road), SpeedController(), ComfortMeter(fs=hz)
        pos, yaw = road.pose(s0)
        veh.reset(pos, yaw, v_kmh / 3.6)
        tandem_x = veh.truck.p.tandem_x
        ltr = []
        for k in range(round(seconds * hz)):
            ref, _, vel, _, rot = veh.truck.base_state()
            tandem = ref + rot @ np.array([tandem_x, 0.0, 0.0])
            v = float(vel @ rot[:, 0])
            yaw_now = float(np.arctan2(rot[1, 0], rot[0, 0]))
            steer = driver.steer(tandem[0], tandem[1], yaw_now, v)
            cmd = cruise.control(v_kmh / 3.6, v, 1.0 / hz)
            s = veh.step(Controls(cmd.throttle, cmd.brake, cmd.retarder, steer))
            if k > 2 * hz:
                meter.update(*s.seat_accel)
                ltr.append(np.abs(s.ltr_axle))
        ltr = np.array(ltr)
        n = round(0.1 * hz)
        c = np.cumsum(np.vstack([np.zeros(3), ltr]), axis=0)
        return meter.a_v, float(np.max((c[n:] - c[:-n]) / n)), float(ltr.max())
    finally:
        pb.disconnect(physicsClientId=cid)


@pytest.mark.slow
def test_halving_the_default_step_changes_the_key_results_by_less_than_2_percent():
    class_b = Road.build(straight_grade(2000.0, 0.0, "B"), np.random.default_rng(1))
    s_curve = Road.build(paper_road(slope=0.02, road_class="B"), np.random.default_rng(1))
    out = {}
    for hz in (DEFAULT_PHYSICS_HZ, 2 * DEFAULT_PHYSICS_HZ):
        out[hz] = (
            _braking_distance(hz),
            _drive(hz, class_b, 60.0, 30.0, 20.0)[0],
            _drive(hz, s_curve, 60.0, 60.0, 150.0)[1],
        )
    coarse, fine = np.array(out[DEFAULT_PHYSICS_HZ]), np.array(out[2 * DEFAULT_PHYSICS_HZ])
    change = np.abs(coarse - fine) / fine
    assert np.all(change < 0.02), dict(zip(("braking", "a_v", "peak LTR"), change, strict=True))
