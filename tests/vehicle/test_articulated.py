"""The tractor-semitrailer: derived statics, the coupling, the low-speed turn against the
kinematic off-tracking formula, straight braking without jackknife or trailer swing."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from truckgym.envs.roads import Road
from truckgym.envs.roads.alignment import GradeSection, arc, clothoid, tangent
from truckgym.envs.roads.spec import RoadSpec, RoughnessSpec
from truckgym.envs.vehicle.articulated import ArticulatedParams
from truckgym.envs.vehicle.config import VehicleConfig
from truckgym.envs.vehicle.driver import PathFollower, SpeedController
from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.params import G
from truckgym.envs.vehicle.vehicle import Controls, Vehicle

HZ = 240
NAME = "tractor_semitrailer_6axle"


def test_design_loads_fix_payload_and_fifth_wheel():
    """Rated: the design group loads exactly; the statics by hand from the TOML's numbers."""
    p = ArticulatedParams.from_asset()
    loads = p.static_axle_loads
    assert loads == pytest.approx((7000, 9000, 9000, 8000, 8000, 8000), abs=1e-6)
    assert p.gross_mass == pytest.approx(49000.0)
    # by hand: the kingpin carries 25 t less the tractor's curb; the trailer axles 24 t
    tractor_curb = 5200 + 1200 + (581 + 2 * (82.7 + 90)) + 2 * (746.4 + 4 * 90)
    trailer_unsprung = 3 * (529.4 + 4 * 90)
    assert p.tractor_curb == pytest.approx(tractor_curb)
    assert p.rated_payload_mass == pytest.approx(
        (25000 - tractor_curb) + (24000 - trailer_unsprung) - 5000
    )
    # the fifth wheel ahead of the tandem centre (a tractor's usual 0.3-0.7 m lead), and the
    # payload between the kingpin and the trailer axles
    assert 0.3 < p.fifth_wheel_x - p.tandem_x < 0.8
    assert p.trailer_axle_x[2] < p.payload_cg[0] < 0.0
    empty = dataclasses.replace(p, payload_fraction=0.0)
    assert empty.gross_mass == pytest.approx(p.curb_mass)
    assert empty.static_stability_factor() > p.static_stability_factor() > 0.3


def test_config_of_the_combination():
    c = VehicleConfig.from_preset(NAME, 1.2)
    assert [a.tires for a in c.axles] == ["single", *["dual"] * 5]
    assert [a.unit for a in c.axles] == ["tractor"] * 3 + ["trailer"] * 3
    assert c.wheel_groups == ((0, 1), (2, 3, 4, 5), tuple(range(6, 12)))
    assert c.endurance_brake_kind == "exhaust"
    assert 4.8 < VehicleConfig.from_preset(NAME).power_to_weight < 5.4  # [kW/t] Lin et al. 5.2
    assert c.brake_torques[6:].min() > 0 and not c.parking_wheels[6:].any()


def _circle(radius: float) -> Road:
    horiz = (tangent(40.0), clothoid(40.0, 0.0, 1.0 / radius), arc(radius, deflection_deg=300.0))
    spec = RoadSpec(
        horizontal=horiz,
        vertical=(GradeSection(sum(e.length for e in horiz), 0.0),),
        design_speed=40.0,
        roughness=RoughnessSpec.default(road_class=None),
        name="circle",
    )
    return Road.build(spec, np.random.default_rng(0))


@pytest.mark.slow
def test_low_speed_turn_articulation_matches_the_kinematic_formula(client):
    """At 10 km/h on a 60 m circle the tires hardly slip: the articulation angle is the
    kinematic off-tracking one, atan(L2 / R2) - atan(c / R1) with R1 the tractor tandem's
    radius, c the fifth wheel's lead over it, L2 the kingpin to trailer-axle-centre distance
    and R2 = sqrt(R1^2 + c^2 - L2^2). Tolerance 5 % (the issue's): the tire slip angles at
    0.15 m/s^2 and the three trailer axles' scrub move it by about 1 %."""
    c = VehicleConfig.from_preset(NAME)
    road = _circle(60.0)
    veh = Vehicle(client, PlaneGround(), config=c)
    driver, cruise = PathFollower(road), SpeedController(c.driver)
    p = veh.truck.p
    pos, yaw = road.pose(5.0)
    veh.reset([pos[0], pos[1], 0.0], yaw, speed=10 / 3.6)
    radius, gamma = [], []
    centre = None
    for k in range(75 * HZ):
        ref, _, vel, _, rot = veh.truck.base_state()
        tandem = ref + rot @ np.array([p.tandem_x, 0.0, 0.0])
        v = float(vel @ rot[:, 0])
        steer = driver.steer(tandem[0], tandem[1], float(np.arctan2(rot[1, 0], rot[0, 0])), v)
        cmd = cruise.control(10 / 3.6, v, 1.0 / HZ)
        veh.step(Controls(cmd.throttle, cmd.brake, cmd.retarder, steer))
        if k > 45 * HZ and k % HZ == 0:
            radius.append(tandem[:2].copy())
            gamma.append(veh.truck.articulation())
    pts = np.array(radius)
    # the circle through the tandem's path (least squares): its radius is R1
    a = np.column_stack([2 * pts, np.ones(len(pts))])
    sol, *_ = np.linalg.lstsq(a, (pts**2).sum(axis=1), rcond=None)
    centre = sol[:2]
    r1 = float(np.mean(np.linalg.norm(pts - centre, axis=1)))
    lead = p.fifth_wheel_x - p.tandem_x  # [m] c
    l2 = -float(np.mean(p.trailer_axle_x))  # [m]
    r2 = math.sqrt(r1 * r1 + lead * lead - l2 * l2)
    expected = math.atan(l2 / r2) - math.atan(lead / r1)  # [rad]
    measured = float(np.mean(gamma))
    assert np.std(gamma) < 0.01 * abs(measured)  # steady
    assert abs(measured) == pytest.approx(expected, rel=0.05)
    assert measured < 0.0  # left turn: the trailer's heading lags the tractor's (clockwise)
    print(
        f"articulation {math.degrees(measured):.3f} deg, kinematic {math.degrees(expected):.3f}"
        f" deg, R1 {r1:.2f} m"
    )


@pytest.mark.parametrize("payload", [0.0, 1.0])
def test_straight_braking_at_mu_08_without_jackknife_or_swing(client, payload):
    """Full pedal from 60 km/h on theta 0.8: the combination stops straight (no jackknife, no
    trailer swing), decelerating at most mu g."""
    c = VehicleConfig.from_preset(NAME, payload)
    veh = Vehicle(client, PlaneGround(0.0, 0.8), config=c)
    veh.reset([0.0, 0.0, 0.0], 0.0, speed=60 / 3.6)
    arts, speeds = [], []
    for _ in range(12 * HZ):
        s = veh.step(Controls(brake=1.0, neutral=True))
        arts.append(veh.truck.articulation())
        speeds.append(s.speed)
        if s.speed < 0.3:
            break
    speeds = np.array(speeds)
    assert speeds[-1] < 0.3
    assert np.max(np.abs(arts)) < math.radians(0.5)
    assert abs(s.position[1]) < 0.05  # [m] no swing off the line
    n = HZ // 4
    decel = (speeds[:-n] - speeds[n:]) / 0.25  # [m/s^2] over 0.25 s
    assert np.max(decel) <= 0.8 * G * 1.05  # 5 %: the LuGre static peak over the sliding mu


@pytest.mark.parametrize("payload", [0.0, 0.6, 1.5])
def test_dual_contacts_have_the_identified_brush_stiffness_at_their_static_load(client, payload):
    """The LuGre brush's slip and cornering stiffness per unit load are delta0 L / 2 (L the
    patch length): a dual pair's contact is fitted at its static load, so that there its patch
    is the identification's (docs/tires.md: delta0 from the Pac2002 stiffnesses at 35 kN and
    0.239 m) whatever the payload. Each tire's own patch at half the pair's load gave the pairs
    55-65 % of it (C_alpha/F_z 3.2-3.7 against the steer tire's 5.3): an oversteering tractor
    (test below)."""
    veh = Vehicle(client, PlaneGround(), config=VehicleConfig.from_preset(NAME, payload))
    t = veh.truck
    qa1, qa2 = t.p.contact_length
    ratio = t.design_wheel_load / t.fz_nominal_wheel
    patch = 2.0 * t.r0 * (qa2 * ratio + qa1 * np.sqrt(ratio))  # [m] as _contact.wheel_contact
    dual = np.repeat(np.array(t.p.tires_per_wheel), 2) > 1
    assert dual.tolist() == [False] * 2 + [True] * 10
    assert patch[dual] == pytest.approx(2.0 * t.r0 * (qa1 + qa2), rel=1e-12)  # 0.239 m
    assert t.fz_nominal_wheel[~dual] == pytest.approx(35000.0)  # single tires: FNOMIN, as before


@pytest.mark.parametrize("payload", [0.0, 0.6])
def test_hot_braked_descent_at_90_kmh_keeps_its_heading(client, payload):
    """6 % down a plane at 90 km/h, the drums at 300 C (past the 260 C fade onset), gear held,
    the cruise controller on the exhaust brake and the drums, no steering, the heading 0.1 mrad
    off the fall line. Before the dual contacts were fitted at their static load this heading
    error grew as exp(0.35 t) at payload 0.6 (exp(1.0 t) empty; the same rate at 480 Hz, with
    ABS, from cold drums) and the combination turned across the plane within 30 s; from
    rounding alone it did after 90 s (eval/gsrs_compare.py). Now it keeps its heading, the
    articulation stays at rounding and the left and right drums heat alike."""
    grade, v0, yaw0 = 0.06, 90 / 3.6, 1e-4
    c = VehicleConfig.from_preset(NAME, payload)
    veh = Vehicle(client, PlaneGround(grade), config=c)
    veh.reset(np.zeros(3), yaw0, v0, pitch=math.atan(grade), brake_temperature=300.0)
    cruise = SpeedController(c.driver)
    k_drv = HZ // 10
    s, ctl, yaws, arts = None, None, [], []
    for i in range(30 * HZ):
        if i % k_drv == 0:
            cmd = cruise.control(v0, v0 if s is None else s.speed, k_drv / HZ, grade=-grade)
            ctl = Controls(cmd.throttle, cmd.brake, cmd.retarder, 0.0, hold_gear=True)
        s = veh.step(ctl)
        yaws.append(s.yaw)
        arts.append(veh.truck.articulation())
    assert np.max(np.abs(yaws)) < 1.5 * yaw0  # was 1 rad (57 deg) by 30 s
    assert np.max(np.abs(arts)) < 1e-5  # [rad] was 7 deg
    assert abs(s.position[1]) < 0.25  # [m] the 0.1 mrad heading over 750 m: 0.075 m (was 58 m)
    assert ctl.brake > 0.0  # the drums take part
    assert abs(s.speed - v0) < 0.5  # [m/s] held
    t = veh.brakes.temperature
    assert np.max(np.abs(t[0::2] - t[1::2])) < 1e-3  # [C] left and right drums alike
