"""The validation suite of every vehicle preset (issue 13, "Validation"; figures in
docs/vehicle.md, "Vehicles (presets)").

Each check drives the preset's own :class:`VehicleConfig` (body, tires, driveline, endurance
brake, brakes, driver) at the payload named. The static axle loads and gross mass at payload
0, 1 and 1.5 are in test_config.py (``test_settled_wheel_loads_match_the_config_axle_loads``);
the UN ECE R13 Type II and II-A runs in tests/eval/test_r13.py.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from truckgym.envs.roads import Road
from truckgym.envs.roads.alignment import GradeSection, arc, clothoid, tangent
from truckgym.envs.roads.spec import RoadSpec, RoughnessSpec
from truckgym.envs.tires import LuGreParams
from truckgym.envs.vehicle.config import VehicleConfig
from truckgym.envs.vehicle.driver import PathFollower, SpeedController
from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.resistance import coast_down_acceleration
from truckgym.envs.vehicle.truck import DEFAULT_PHYSICS_HZ, Truck
from truckgym.envs.vehicle.vehicle import Controls, Vehicle

#: the presets validated here; the tractor-semitrailer joins when its preset exists
PRESETS = ("rigid_6x4_retarder", "rigid_6x4_exhaust", "tractor_semitrailer_6axle")
HZ = DEFAULT_PHYSICS_HZ
G_CLIENT = 9.81  # [m/s^2] the gravity of the tests' PyBullet clients (conftest.py)


def _vehicle(client, name, payload, ground, **kwargs) -> Vehicle:
    return Vehicle(client, ground, config=VehicleConfig.from_preset(name, payload), **kwargs)


def _rolling_mass(veh: Vehicle) -> float:
    """[kg] the wheels' spin inertia as mass at the rolling radius (neutral: no driveline)."""
    t = veh.truck
    r_e = t.r0 - t.design_wheel_load / t.k_wheel / 3.0
    return float(np.sum(t.spin_inertia_wheel / r_e**2))


def test_the_preset_list_is_a_subset_of_the_packaged_presets():
    assert set(PRESETS) <= set(VehicleConfig.presets())


# ------------------------------------------------------------------------------ coast-down
@pytest.mark.parametrize("payload", [0.0, 1.0])
@pytest.mark.parametrize("name", PRESETS)
def test_coast_down_with_drag_matches_the_road_load_closed_form(
    client, name, payload, record_property
):
    """Neutral on a level plane from 25 m/s for 20 s: the mean deceleration is the road-load
    closed form (``resistance.coast_down_acceleration``: rolling resistance and aerodynamic
    drag at the speeds passed through) with the rolling mass factor M / (M + sum J / r^2)."""
    veh = _vehicle(client, name, payload, PlaneGround(0.0))
    veh.reset([0.0, 0.0, 0.0], 0.0, speed=25.0)
    v = np.array([veh.step(Controls(neutral=True)).speed for _ in range(20 * HZ)])
    i0, i1 = 2 * HZ, len(v) - 1
    a = (v[i1] - v[i0]) / ((i1 - i0) / HZ)
    cfg = veh.config
    m = cfg.gross_mass
    a_road = np.mean(
        coast_down_acceleration(v[i0:i1], 0.0, m, cfg.wheel.rolling_resistance, cfg.road_loads)
    )
    a_ref = a_road * m / (m + _rolling_mass(veh))
    record_property("coast_down", {"a": a, "a_ref": a_ref, "error": a / a_ref - 1.0})
    assert a == pytest.approx(a_ref, rel=0.03)  # the 3 %


# ------------------------------------------------------------------------------ braking
@pytest.mark.parametrize("theta", [1.0, 0.5])
@pytest.mark.parametrize("payload", [0.0, 1.0])
@pytest.mark.parametrize("name", PRESETS)
def test_full_braking_never_beats_adhesion(client, name, payload, theta, record_property):
    """Full pedal in neutral from 20 m/s on a level plane of adhesion theta: the mean
    deceleration to rest is at most theta mu_s g (the LuGre peak friction) and over any 0.1 s
    at most (theta mu_s + delta2 v0) g (plus the viscous term at the sliding speed); straight."""
    lugre = LuGreParams.from_asset()
    veh = _vehicle(client, name, payload, PlaneGround(0.0, theta))
    v0 = 20.0
    veh.reset([0.0, 0.0, 0.0], 0.0, speed=v0)
    x0 = veh.truck.base_state()[0].copy()
    v, s = [v0], None
    for _ in range(30 * HZ):
        s = veh.step(Controls(brake=1.0, neutral=True))
        v.append(s.speed)
        if s.speed < 0.05:
            break
    v = np.array(v)
    assert s.speed < 0.05, "did not stop in 30 s"
    distance = float(s.position[0] - x0[0])
    mean = v0**2 / (2.0 * distance) / G_CLIENT  # [g]
    n = HZ // 10
    window = np.max((v[:-n] - v[n:]) / 0.1) / G_CLIENT  # [g]
    record_property(
        "braking",
        {
            "mean_g": mean,
            "window_g": window,
            "distance": distance,
            "lateral": float(s.position[1] - x0[1]),
        },
    )
    assert 0.3 * theta < mean <= theta * lugre.mu_sx
    assert window <= theta * lugre.mu_sx + lugre.delta2_x * v0
    assert abs(float(s.position[1] - x0[1])) < 0.05  # [m] straight


# ------------------------------------------------------------------------------ parking
@pytest.mark.slow
@pytest.mark.parametrize("name", PRESETS)
def test_parked_on_10_percent_creeps_less_than_1_cm_in_60_s(client, name, record_property):
    """Payload 1.5 (the hard case: the most grade force on the spring brakes of the tandem),
    parked (``Controls(park=True)``, neutral) at rest on 10 % for 60 s. Creep is the chassis
    reference's motion down the slope, in the plane; its motion along the plane's normal is the
    suspension and tires settling from the design height (the truck is placed level with every
    joint at zero), not creep."""
    grade = 0.10
    veh = _vehicle(client, name, 1.5, PlaneGround(grade))
    veh.reset([0.0, 0.0, 0.0], 0.0, pitch=math.atan(grade))
    x = []
    for _ in range(60 * HZ):
        s = veh.step(Controls(park=True, neutral=True))
        x.append(s.position.copy())
    x = np.array(x) - x[0]
    assert np.all(np.isfinite(x))
    down = np.array([1.0, 0.0, -grade]) / math.hypot(1.0, grade)  # [-] downhill, in the plane
    normal = np.array([grade, 0.0, 1.0]) / math.hypot(1.0, grade)
    creep = x @ down  # [m]
    record_property(
        "creep",
        {
            "final_m": float(creep[-1]),
            "max_m": float(np.max(np.abs(creep))),
            "after_1s_m": float(creep[-1] - creep[HZ]),
            "settle_m": float(x[-1] @ normal),
            "lateral_m": float(x[-1, 1]),
        },
    )
    assert np.max(np.abs(creep)) < 0.01  # [m] the 1 cm in 60 s
    assert abs(creep[-1] - creep[HZ]) < 1e-3  # [m] after the first second: no creep


# ------------------------------------------------------------------------------ circle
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


@pytest.mark.parametrize("name", PRESETS)
def test_steady_circle_lateral_acceleration_is_v2_over_r(client, name, record_property):
    """The preset's driver (path follower and cruise control) on a 100 m circle at 8 m/s,
    payload 1: mean lateral acceleration v^2 / R_lane within 2 %."""
    road = _circle_road(100.0, 1)
    cfg = VehicleConfig.from_preset(name, 1.0)
    veh = Vehicle(client, PlaneGround(), config=cfg)
    driver, cruise = PathFollower(road, cfg.driver), SpeedController(cfg.driver)
    pos, yaw = road.pose(5.0)
    veh.reset([pos[0], pos[1], 0.0], yaw, speed=8.0)
    tandem_x = veh.truck.p.tandem_x
    rows = []
    for k in range(40 * HZ):
        ref, _, vel, _, rot = veh.truck.base_state()
        tandem = ref + rot @ np.array([tandem_x, 0.0, 0.0])
        v = float(vel @ rot[:, 0])
        steer = driver.steer(tandem[0], tandem[1], float(np.arctan2(rot[1, 0], rot[0, 0])), v)
        cmd = cruise.control(8.0, v, 1.0 / HZ)
        s = veh.step(Controls(cmd.throttle, cmd.brake, cmd.retarder, steer))
        if k > 25 * HZ:
            rows.append((s.speed, s.accel_lat, driver.lateral_error))
    rows = np.array(rows)
    r_lane = 100.0 - road.spec.cross_section.lane_centre
    a_ref = np.mean(rows[:, 0]) ** 2 / r_lane
    record_property(
        "circle",
        {
            "a_y": float(np.mean(rows[:, 1])),
            "a_ref": float(a_ref),
            "error": float(np.mean(rows[:, 1]) / a_ref - 1.0),
            "lane_error": float(np.max(np.abs(rows[:, 2]))),
        },
    )
    assert np.max(np.abs(rows[:, 2])) < 0.3  # [m] holds the lane
    assert np.mean(rows[:, 1]) == pytest.approx(a_ref, rel=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("name", PRESETS)
def test_speed_ramp_on_the_circle_lifts_a_wheel_below_the_static_stability_factor(
    client, name, record_property
):
    """The lift-off manoeuvre of test_vehicle.py for each preset's body at payload 1: the
    driver holds the 100 m circle while an ideal PI drive on the driven wheels ramps the speed
    at 0.05 m/s^2 until a wheel lifts; a_y = v r then lies within 0.55-1.0 of the preset's own
    static stability factor T / 2h (suspension roll, tire compliance and the axles' uneven
    roll stiffness lower the first lift below the rigid-body bound: 0.6-0.8 SSF measured on
    heavy trucks, Winkler & Ervin, UMTRI)."""
    cfg = VehicleConfig.from_preset(name, 1.0)
    road = _circle_road(100.0, 8)
    ground = PlaneGround()
    ground.load(client)
    truck = Truck(client, ground, params=cfg.body, wheel=cfg.wheel, layout_name=cfg.layout)
    driver = PathFollower(road, cfg.driver)
    driven = np.array([ax.driven for ax in cfg.axles for _ in range(2)])
    pos, yaw = road.pose(5.0)
    v0, ramp = 12.0, 0.05  # [m/s], [m/s^2]
    truck.reset([pos[0], pos[1], 0.0], yaw, v0)
    r_e = truck.r0 - truck.design_wheel_load / truck.k_wheel / 3  # [m]
    zero = np.zeros(len(cfg.wheels))
    integral, lifted = 0.0, None
    for k in range(round(300 * HZ)):
        t = k / HZ
        ref, _, vel, ang, rot = truck.base_state()
        tandem = ref + rot @ np.array([truck.p.tandem_x, 0.0, 0.0])
        v = float(vel @ rot[:, 0])
        steer = driver.steer(tandem[0], tandem[1], float(np.arctan2(rot[1, 0], rot[0, 0])), v)
        err = v0 + ramp * max(0.0, t - 5.0) - v
        integral += err / HZ
        force = cfg.gross_mass * (ramp + 0.5 * err + 0.05 * integral)  # [N]
        s = truck.step(np.where(driven, force * r_e / driven.sum(), 0.0), zero, steer)
        left, right = s.fz[0::2], s.fz[1::2]
        ltr = (right - left) / (right + left)
        if np.max(np.abs(ltr)) >= 1.0:
            lifted = (v * float(rot[:, 2] @ ang), ltr)
            break
    assert lifted is not None, "no wheel lifted"
    ratio = lifted[0] / G_CLIENT / cfg.static_stability_factor()
    record_property(
        "lift",
        {
            "a_y_g": lifted[0] / G_CLIENT,
            "ssf": cfg.static_stability_factor(),
            "ratio": ratio,
            "ltr": lifted[1].tolist(),
        },
    )
    assert 0.55 < ratio < 1.0, ratio
    ltr = lifted[1]
    trailer = np.array([ax.unit == "trailer" for ax in cfg.axles])
    # left turn: the unit that lifts leans hard on its right wheels (as test_vehicle.py's
    # rigid truck, every axle > 0.7); a tractor-semitrailer's trailer lifts first and its
    # tractor, coupled through the fifth wheel's roll, leans less but the same way
    lifting = trailer if trailer.any() else ~trailer
    assert np.all(ltr[lifting] > 0.7), ltr
    assert np.all(ltr > 0.0), ltr


# ------------------------------------------------------------------------------ time step
def _braking_distance(name: str, payload: float, hz: float) -> float:
    cid = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0, 0, -G_CLIENT, physicsClientId=cid)
        veh = _vehicle(cid, name, payload, PlaneGround(), dt=1.0 / hz)
        veh.reset([0.0, 0.0, 0.0], 0.0, 60 / 3.6)
        x0 = veh.truck.base_state()[0][0]
        for _ in range(round(30 * hz)):
            s = veh.step(Controls(brake=1.0, neutral=True))
            if s.speed < 0.05:
                break
        return float(s.position[0] - x0)
    finally:
        pb.disconnect(physicsClientId=cid)


@pytest.mark.parametrize("payload", [0.0, 1.0])
@pytest.mark.parametrize("name", PRESETS)
def test_halving_the_default_step_changes_the_braking_distance_by_less_than_2_percent(
    name, payload, record_property
):
    """Full braking from 60 km/h (neutral) at the default rate and at twice it (the seat a_v
    and the peak LTR of the default truck: test_timestep.py)."""
    coarse = _braking_distance(name, payload, DEFAULT_PHYSICS_HZ)
    fine = _braking_distance(name, payload, 2 * DEFAULT_PHYSICS_HZ)
    record_property("timestep", {"coarse": coarse, "fine": fine, "change": coarse / fine - 1})
    assert abs(coarse - fine) / fine < 0.02, (coarse, fine)
