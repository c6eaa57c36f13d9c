"""Ten simulated minutes downhill in the test process: finite throughout, energy books closed,
memory flat. The thirty-minute runs of every preset (the same 4 %, 50 km/h, class-B descent, with
the books to 1 %) are in test_presets_longrun.py."""

from __future__ import annotations

import numpy as np
import pytest

from truckgym._system import rss_mb
from truckgym.envs.roads import Road, straight_grade
from truckgym.envs.vehicle.driver import PathFollower, SpeedController
from truckgym.envs.vehicle.params import G
from truckgym.envs.vehicle.vehicle import Controls, Vehicle


@pytest.mark.slow
def test_ten_minutes_downhill(client):
    """4 % for 8.8 km at 50 km/h with cruise control (retarder, held gear, brakes as needed).

    The potential and kinetic energy released must equal what the forces took out: wheel
    friction (brakes + rolling resistance), the driveline (engine braking and retarder),
    aerodynamic drag and tire slip, up to the suspension dampers' share, which is positive and
    small (< 3 %). A numerical energy source would show up as a negative remainder.

    Ten minutes, not thirty: the thirty-minute claims (finite throughout, the books closed, the
    speed held, no brake failure) are checked on the same descent for every preset by
    test_presets_longrun.py::test_thirty_minutes_downhill_closes_the_energy_books, to 1 %. What only
    this test checks is that a Vehicle stepped in this process leaks no memory; the bound is
    the thirty-minute run's 20 MB scaled to ten minutes, the same leak rate (measured: 0.0 MB
    over 7 minutes)."""
    minutes, v_kmh, grade = 10.0, 50.0, 0.04
    length = v_kmh / 3.6 * minutes * 60 + 500
    road = Road.build(
        straight_grade(length, grade, "B", lead_in=100.0, runout=0.0), np.random.default_rng(3)
    )
    veh = Vehicle(client, road)
    driver, cruise = PathFollower(road), SpeedController()
    pos, yaw = road.pose(150.0)
    veh.reset(pos, yaw, v_kmh / 3.6, pitch=float(np.arctan(grade)))
    dt, m, truck = veh.dt, veh.truck.p.gross_mass, veh.truck
    hz = round(1.0 / dt)
    books = dict.fromkeys(("friction", "driveline", "aero", "tire"), 0.0)
    speeds = []
    for k in range(round(minutes * 60 * hz)):
        ref, _, vel, _, rot = truck.base_state()
        tandem = ref + rot @ np.array([truck.p.tandem_x, 0.0, 0.0])
        v = float(vel @ rot[:, 0])
        steer = driver.steer(tandem[0], tandem[1], float(np.arctan2(rot[1, 0], rot[0, 0])), v)
        cmd = cruise.control(v_kmh / 3.6, v, dt, grade=-grade)
        s = veh.step(Controls(cmd.throttle, cmd.brake, cmd.retarder, steer, hold_gear=True))
        tires = s.tires
        if k == hz:  # open the books after the first second
            z0, ke0 = s.position[2], 0.5 * m * s.speed**2
            books = dict.fromkeys(books, 0.0)
            rss_start = rss_mb()
        r_e = truck.r0 - tires.fz / truck.k_tire / 3.0
        books["friction"] += float(np.sum(np.abs(tires.friction_torque * tires.omega))) * dt
        books["driveline"] += -float(np.sum(tires.drive_torque * tires.omega)) * dt
        books["aero"] += s.aero_force * s.speed * dt
        slip_power = tires.fx * (tires.omega * r_e - tires.vx) - tires.fy * tires.vy
        books["tire"] += float(np.sum(slip_power)) * dt
        if k % hz == 0:
            assert np.all(np.isfinite(tires.fz)) and np.isfinite(s.speed)
            speeds.append(s.speed)
    released = m * G * (z0 - s.position[2]) + ke0 - 0.5 * m * s.speed**2  # [J]
    remainder = (released - sum(books.values())) / released
    assert 0.0 < remainder < 0.03, (books, released)
    assert abs(np.mean(speeds[60:]) - v_kmh / 3.6) < 0.5  # [m/s] cruise held
    assert not s.brake_failed
    growth = rss_mb() - rss_start
    assert not growth > 20.0 * minutes / 30.0  # [MB] flat (NaN where /proc is missing)
