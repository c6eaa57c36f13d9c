"""The complete truck: driveline, brakes, drag and driver on top of the body and tires."""

from __future__ import annotations

import numpy as np
import pytest

from truckgym.envs.roads import Road
from truckgym.envs.roads.alignment import GradeSection, arc, clothoid, tangent
from truckgym.envs.roads.spec import RoadSpec, RoughnessSpec
from truckgym.envs.vehicle.driver import PathFollower, SpeedController, default_params
from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.params import G, TruckParams
from truckgym.envs.vehicle.resistance import aero_drag_force
from truckgym.envs.vehicle.truck import DEFAULT_PHYSICS_HZ, DRIVEN, Truck
from truckgym.envs.vehicle.vehicle import Controls, Vehicle

HZ = DEFAULT_PHYSICS_HZ


def test_full_throttle_accelerates_through_the_gears(client):
    veh = Vehicle(client, PlaneGround())
    veh.reset([0.0, 0.0, 0.0], 0.0, speed=5.0)
    gears, speeds = [], []
    for _ in range(25 * HZ):
        s = veh.step(Controls(throttle=1.0))
        gears.append(s.gear)
        speeds.append(s.speed)
    assert np.all(np.isfinite(speeds))
    assert speeds[-1] > 12.0  # [m/s] 25 t, 250 kW: ~45 km/h after 25 s (driveline doc: 0-60 35 s)
    assert max(gears) > min(gears) + 3  # automatic upshifts
    assert np.all(np.diff(speeds[HZ:]) > -0.05)  # no braking from shifting (torque breaks only)


def test_coast_down_with_drag_matches_the_closed_form(client):
    """The issue's oracle: a = g (sin - f_r cos) - F_drag / m, with the rolling mass factor."""
    grade = 0.03
    veh = Vehicle(client, PlaneGround(grade))
    veh.reset([0.0, 0.0, 0.0], 0.0, speed=20.0, pitch=np.arctan(grade))
    v = []
    for _ in range(10 * HZ):
        v.append(veh.step(Controls(neutral=True)).speed)
    v = np.array(v)
    i0, i1 = 2 * HZ, len(v) - 1
    a = (v[i1] - v[i0]) / ((i1 - i0) / HZ)
    t = veh.truck
    m = t.p.gross_mass
    th = np.arctan(grade)
    drag = float(np.mean(aero_drag_force(v[i0:i1], veh.road_loads)))
    r_e = t.r0 - t.design_wheel_load.mean() / t.k_tire / 3
    a_ref = (m * G * (np.sin(th) - t.wheel.rolling_resistance * np.cos(th)) - drag) / (
        m + 6 * t.wheel.spin_inertia / r_e**2
    )
    assert a == pytest.approx(a_ref, rel=0.03)  # the 3 %


def test_braking_down_a_grade_heats_the_drums_by_the_energy_absorbed(client):
    """Hold 15 m/s down 6 % with the service brake: the drums' heat input is the brake work,
    and it is close to the potential energy released minus rolling, drag and engine losses."""
    grade = 0.06
    veh = Vehicle(client, PlaneGround(grade))
    veh.reset([0.0, 0.0, 0.0], 0.0, speed=15.0, pitch=np.arctan(grade))
    x0 = veh.truck.base_state()[0].copy()
    work = 0.0
    for _ in range(30 * HZ):
        v = veh.truck.base_state()[2][0]
        pedal = float(np.clip(0.5 * (v - 15.0) + 0.1, 0.0, 1.0))
        s = veh.step(Controls(brake=pedal, neutral=True))
        work += float(np.sum(s.brake_power)) / HZ  # [J]
    veh.flush_heat()
    assert np.all(veh.brakes.temperature > veh.brakes.params.ambient_temperature + 20.0)
    assert np.sum(veh.brakes.heat_input) == pytest.approx(work, rel=1e-9)
    drop = (x0[2] - s.position[2]) * TruckParams.from_asset().gross_mass * G  # [J]
    assert 0.5 * drop < work < drop  # the rest: rolling resistance, drag, tire slip


def _circle_road(radius: float, laps: int) -> Road:
    laps_ = [arc(radius, deflection_deg=360.0) for _ in range(laps)]
    horiz = (tangent(60.0), clothoid(40.0, 0.0, 1.0 / radius), *laps_)
    total = sum(e.length for e in horiz)
    spec = RoadSpec(
        horizontal=horiz,
        vertical=(GradeSection(total, 0.0),),
        design_speed=40.0,
        roughness=RoughnessSpec.default(road_class=None),
        name="circle",
    )
    return Road.build(spec, np.random.default_rng(0))


def test_driver_holds_a_100_m_circle_and_lateral_acceleration_is_v2_over_r(client):
    road = _circle_road(100.0, 1)
    veh = Vehicle(client, PlaneGround())  # flat contact; the road gives the driver its lane
    driver, cruise = PathFollower(road), SpeedController()
    p = veh.truck.p
    pos, yaw = road.pose(5.0)
    veh.reset([pos[0], pos[1], 0.0], yaw, speed=8.0)
    rows = []
    for k in range(40 * HZ):
        ref, _, vel, _, rot = veh.truck.base_state()
        tandem = ref + rot @ np.array([p.tandem_x, 0.0, 0.0])
        v = float(vel @ rot[:, 0])
        steer = driver.steer(tandem[0], tandem[1], float(np.arctan2(rot[1, 0], rot[0, 0])), v)
        cmd = cruise.control(8.0, v, 1.0 / HZ)
        s = veh.step(Controls(cmd.throttle, cmd.brake, cmd.retarder, steer))
        if k > 25 * HZ:
            rows.append((s.speed, s.accel_lat, driver.lateral_error, s.ltr))
    rows = np.array(rows)
    r_lane = 100.0 - road.spec.cross_section.lane_centre  # the right lane is outside the centre
    assert np.max(np.abs(rows[:, 2])) < 0.3  # [m] holds the lane (tandem reference)
    a_ref = np.mean(rows[:, 0]) ** 2 / r_lane
    assert np.mean(rows[:, 1]) == pytest.approx(a_ref, rel=0.02)  # the 2 %
    assert np.mean(rows[:, 3]) > 0.0  # left turn: load moves to the right wheels


def test_controls_are_validated():
    with pytest.raises(ValueError, match="throttle"):
        Controls(throttle=1.5)
    with pytest.raises(ValueError, match="steer"):
        Controls(steer=np.nan)


@pytest.mark.slow
def test_speed_ramp_on_the_100_m_circle_ends_in_wheel_lift_off(client):
    """The issue's manoeuvre: the driver holds the 100 m circle while the speed ramps up at
    0.05 m/s^2 until a wheel lifts (LTR = 1 on an axle).

    The drive is a test rig's (an ideal PI torque on the tandem wheels, through our tires):
    the 250 kW engine cannot pull the loaded truck past 19.8 m/s against the cornering drag
    at 0.38 g. The rigid-body bound is the static stability factor T / 2h; suspension roll
    (the sprung CG moves outwards), tire compliance and the uneven roll stiffness of the axles
    lower the threshold of the first wheel lift: heavy trucks measure 0.6-0.8 of their SSF
    (Winkler & Ervin, UMTRI), so the band asserted is (0.55, 1.0) x SSF. The lateral
    acceleration is v r (steady turning: v^2 / R of the path actually driven).

    The same run measures the truck's understeer gradient (steering angle minus L / R against
    a_y below 0.3 g), which the driver's feed-forward uses (assets/vehicle/driver.toml)."""
    road = _circle_road(100.0, 8)
    ground = PlaneGround()
    ground.load(client)
    truck = Truck(client, ground)
    driver = PathFollower(road)
    p = truck.p
    pos, yaw = road.pose(5.0)
    v0, ramp = 12.0, 0.05  # [m/s], [m/s^2]
    truck.reset([pos[0], pos[1], 0.0], yaw, v0)
    r_e = truck.r0 - truck.design_wheel_load / truck.k_tire / 3  # [m]
    integral, lifted, rows = 0.0, None, []
    for k in range(round(300 * HZ)):
        t = k / HZ
        ref, _, vel, ang, rot = truck.base_state()
        tandem = ref + rot @ np.array([p.tandem_x, 0.0, 0.0])
        v = float(vel @ rot[:, 0])
        steer = driver.steer(tandem[0], tandem[1], float(np.arctan2(rot[1, 0], rot[0, 0])), v)
        err = v0 + ramp * max(0.0, t - 5.0) - v
        integral += err / HZ
        force = p.gross_mass * (ramp + 0.5 * err + 0.05 * integral)  # [N]
        s = truck.step(np.where(DRIVEN, force * r_e / 4, 0.0), np.zeros(6), steer)
        yaw_rate = float(rot[:, 2] @ ang)
        left, right = s.fz[0::2], s.fz[1::2]
        ltr = (right - left) / (right + left)
        if t > 10.0:
            rows.append((v, yaw_rate, truck.steering.angle, v * yaw_rate, driver.lateral_error))
        if np.max(np.abs(ltr)) >= 1.0:
            lifted = (v * yaw_rate, ltr)
            break
    assert lifted is not None, "no wheel lifted"
    ratio = lifted[0] / G / p.static_stability_factor()
    assert 0.55 < ratio < 1.0, ratio
    assert lifted[1][0] == pytest.approx(1.0)  # the front axle's inner (left) wheel lifts first
    assert np.all(lifted[1] > 0.7)  # left turn: the whole truck leans on its right wheels
    v, r, delta, a_y, e = np.array(rows).T
    linear = a_y < 0.3 * G
    kinematic = (p.axle_x[0] - p.tandem_x) * r / v  # [rad] L / R of the path driven
    slope = np.polyfit(a_y[linear], (delta - kinematic)[linear], 1)[0]  # [rad / (m/s^2)]
    k_us = np.degrees(slope) * G  # [deg/g]
    assert 2.0 < k_us < 6.0  # heavy trucks: a few deg/g (Fancher & Mathew, UMTRI)
    assert default_params().understeer_gradient == pytest.approx(k_us, rel=0.1)
    # [m] pure pursuit keeps a steady offset (tandem scrub, and the understeer above the
    # feed-forward's linear model): 0.5 m at 0.1 g, 1.2 m at 0.3 g, on the carriageway
    assert np.max(np.abs(e[linear])) < 1.5


@pytest.mark.slow
def test_ramp_steer_ends_in_wheel_lift_off_below_the_static_stability_factor(client):
    """At 60 km/h with the steering ramped at 0.5 deg/s, a wheel lifts (LTR = 1 on an axle):
    the same quasi-static threshold as the speed ramp, approached by steering (band as
    there)."""
    p = TruckParams.from_asset()
    veh = Vehicle(client, PlaneGround())
    cruise = SpeedController()
    v0 = 60 / 3.6
    veh.reset([0.0, 0.0, 0.0], 0.0, v0)
    lifted = None
    for k in range(round(120 * HZ)):
        steer = np.radians(0.5) * max(0.0, k / HZ - 2.0)
        _, _, vel, _, rot = veh.truck.base_state()
        cmd = cruise.control(v0, float(vel @ rot[:, 0]), 1.0 / HZ)
        s = veh.step(Controls(cmd.throttle, cmd.brake, cmd.retarder, steer))
        if np.max(np.abs(s.ltr_axle)) >= 1.0:
            lifted = s
            break
    assert lifted is not None, "no wheel lifted"
    ratio = lifted.accel_lat / G / p.static_stability_factor()
    assert 0.55 < ratio < 1.0, ratio
    assert lifted.ltr > 0.7  # the whole truck is close to tipping (left turn: towards the right)
