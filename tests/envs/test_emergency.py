"""The emergency stop (``envs/emergency.py``): the JTG criterion, the manoeuvre on a bare
vehicle (temperature and grade), ABS in a curve at mu 0.3, and the env's ``emergency_stop_at``
option (episode end, info, reward term)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pybullet as pb
import pytest

from truckgym.envs.downhill import CustomRoadEnv
from truckgym.envs.emergency import emergency_stop, sight_distance
from truckgym.envs.reward import RewardWeights
from truckgym.envs.reward import emergency_stop as stop_term
from truckgym.envs.roads.alignment import GradeSection, arc, clothoid, tangent
from truckgym.envs.roads.spec import CrossSection, RoadSpec, RoughnessSpec
from truckgym.envs.vehicle.ground import PlaneGround
from truckgym.envs.vehicle.params import G
from truckgym.envs.vehicle.vehicle import Vehicle

#: peak mu 0.3 in the project's adhesion convention (theta = mu / 0.85, surfaces.toml)
THETA_MU_03 = 0.3 / 0.85


def test_the_sight_distance_formula_closes_on_the_level_table_and_grows_downhill():
    sd = sight_distance()
    assert sd.unverified
    for v, level in zip(sd.design_speed, sd.truck_level, strict=True):
        assert sd.distance(v, 0.0) == pytest.approx(level, abs=0.5)
        assert sd.distance(v, -0.03) < sd.distance(v, -0.06) < sd.distance(v, -0.09)
        assert sd.distance(v, 0.04) < level  # uphill: shorter
    assert math.isinf(sd.distance(60, -0.5))  # the downgrade beats the friction
    assert sd.design_class(53.0) == 60 and sd.design_class(60.0) == 60
    assert sd.design_class(130.0) == 120
    with pytest.raises(ValueError, match="JTG classes"):
        sd.distance(70, 0.0)


@pytest.fixture
def vehicle_on():
    """``vehicle_on(grade, temperature, theta=1)``: a laden default truck at 60 km/h on a plane
    descending ``grade`` with every drum at ``temperature`` [C] (clients closed after)."""
    clients = []

    def _make(grade=0.0, temperature=20.0, theta=1.0, anti_lock=True):
        cid = pb.connect(pb.DIRECT)
        clients.append(cid)
        pb.setGravity(0, 0, -G, physicsClientId=cid)
        veh = Vehicle(cid, PlaneGround(grade, theta), anti_lock=anti_lock)
        veh.reset(
            [0.0, 0.0, 0.0], 0.0, 60 / 3.6, pitch=math.atan(grade), brake_temperature=temperature
        )
        return veh

    yield _make
    for cid in clients:
        pb.disconnect(physicsClientId=cid)


def test_cold_level_stop_from_60_kmh(vehicle_on):
    """R13 Type-0 N3: MFDD >= 5.0 m/s^2; ours 5-7 with ABS, nothing locked, straight."""
    r = emergency_stop(vehicle_on())
    assert r["outcome"] == "stopped" and r["anti_lock"]
    assert 5.0 <= r["mfdd"] <= 7.0
    assert r["peak_deceleration"] >= r["mfdd"]
    assert r["wheel_lock_time"] == 0.0 and r["lateral_deviation"] < 0.01
    assert r["initial_speed"] == pytest.approx(60 / 3.6, rel=1e-3)
    assert r["drum_temperature_start"] == 20.0 and r["drum_temperature_rise"] > 10.0
    assert r["design_speed"] == 60 and abs(r["grade"]) < 1e-3
    assert r["total_distance"] == pytest.approx(r["reaction_distance"] + r["stopping_distance"])
    assert r["margin"] == pytest.approx(r["sight_distance"] - r["total_distance"])


@pytest.mark.isolated  # PyBullet keeps every terrain mesh: in a fork they go with it
def test_the_stopping_distance_rises_with_drum_temperature_once_fade_starts(vehicle_on):
    """Fade starts at 260 C (assets/vehicle/brakes.toml): below it the distance barely moves,
    above it it grows with every step of temperature."""
    d = {
        t: emergency_stop(vehicle_on(temperature=t))["stopping_distance"]
        for t in (20.0, 200.0, 300.0, 350.0, 400.0)
    }
    assert d[200.0] == pytest.approx(d[20.0], rel=0.02)
    assert d[20.0] < d[300.0] < d[350.0] < d[400.0]
    assert d[400.0] > 1.15 * d[20.0]


def test_the_stopping_distance_rises_with_downgrade(vehicle_on):
    runs = [emergency_stop(vehicle_on(grade=g)) for g in (0.0, 0.04, 0.08)]
    d = [r["stopping_distance"] for r in runs]
    assert d[0] < d[1] < d[2]
    assert [r["grade"] for r in runs] == pytest.approx([0.0, -0.04, -0.08], abs=2e-3)
    s = [r["sight_distance"] for r in runs]
    assert s[0] < s[1] < s[2]  # the criterion follows the grade too


def _curve(theta, radius=250.0):
    """A 60 m tangent, a 50 m clothoid into a left arc of ``radius``, level, smooth."""
    hor = (tangent(60.0), clothoid(50.0, 0.0, 1.0 / radius), arc(radius, deflection_deg=90.0))
    total = sum(e.length for e in hor)
    return RoadSpec(
        horizontal=hor,
        vertical=(GradeSection(total, 0.0),),
        design_speed=60.0,
        cross_section=CrossSection.default(
            lane_width=3.75, crossfall=0.02, max_superelevation=0.04
        ),
        roughness=RoughnessSpec.default(road_class=None),
        surface=theta,
        name="curve",
    )


def _episode(env):
    env.reset(seed=0)
    coast = np.array([0.0, -1.0], dtype=np.float32)
    for _ in range(300):
        _, reward, term, trunc, info = env.step(coast)
        if term or trunc:
            return reward, term, info
    raise AssertionError("the episode did not end")


@pytest.mark.parametrize("anti_lock", [True, False])
def test_abs_keeps_the_truck_in_lane_at_mu_03_and_without_it_the_wheels_lock(make, anti_lock):
    """Full brake from 53 km/h in a R 250 m curve at peak mu 0.3: with ABS the driver can steer
    and the truck stops in its lane; without, every wheel locks, the truck slides on the tangent
    and leaves the lane (the episode's lane-departure limit ends the stop)."""
    env = make(
        CustomRoadEnv,
        _curve(THETA_MU_03),
        initial_speed_range=(60, 60),
        anti_lock=anti_lock,
        emergency_stop_at=130.0,
    )
    _, term, info = _episode(env)
    r = info["emergency_stop"]
    assert term and r["station"] >= 130.0
    if anti_lock:
        assert info["termination"] == "emergency_stop" and r["outcome"] == "stopped"
        assert r["max_lane_offset"] < 0.5 and r["wheel_lock_time"] < 0.1
        assert r["abs_cycles"] > 20
    else:
        assert r["max_locked_wheels"] == 6 and r["wheel_lock_time"] > 1.0
        assert info["termination"] == "lane_departure" and r["outcome"] == "lane_departure"
        assert info["reward_terms"]["safety_failure"] == -100.0
        assert info["reward_terms"]["emergency_stop"] == 0.0  # the failure term pays


def _bottom_stop_env(make, roads, **kwargs):
    """A 6 % straight descent, 50 km/h, ABS on, the emergency stop at the bottom."""
    spec = roads.straight(400.0, road_class=None, slope=0.06)
    return make(
        CustomRoadEnv,
        spec,
        initial_speed_range=(50, 50),
        anti_lock=True,
        emergency_stop_at="bottom",
        **kwargs,
    )


def test_the_env_option_stops_at_the_bottom_and_ends_the_episode(make, roads):
    env = _bottom_stop_env(make, roads)
    _, info0 = env.reset(seed=0)
    assert info0["emergency_stop"] is None
    reward, term, info = _episode(env)
    r = info["emergency_stop"]
    assert term and info["termination"] == "emergency_stop" and r["outcome"] == "stopped"
    sd = sight_distance()
    bottom = info["descent"]["end"] - sd.distance(80, info["descent"]["grade"])
    assert bottom <= r["station"] < bottom + 5.0  # one sight distance before the end
    assert r["grade"] == pytest.approx(-0.06, abs=2e-3)
    assert info["speed"] < 0.1 and r["overrun"] == 0.0
    assert info["reward_terms"]["emergency_stop"] == 0.0
    assert reward == pytest.approx(sum(info["reward_terms"].values()))


def test_the_stop_can_be_judged_by_another_design_speed(make, roads):
    """``emergency_stop_design_speed``: the evaluator judges a cell's stop by the cell's speed
    as the design speed (the road's own is 80 km/h here)."""
    env = _bottom_stop_env(make, roads, emergency_stop_design_speed=55.0)
    env.reset(seed=0)
    _, _, info = _episode(env)
    r = info["emergency_stop"]
    sd = sight_distance()
    assert r["design_speed"] == 60.0  # the class at or above 55 km/h
    assert r["sight_distance"] == pytest.approx(sd.distance(60, r["grade"]))
    bottom = info["descent"]["end"] - sd.distance(60, info["descent"]["grade"])
    assert bottom <= r["station"] < bottom + 5.0
    with pytest.raises(ValueError, match="emergency_stop_design_speed"):
        CustomRoadEnv(env.unwrapped.road.spec, emergency_stop_design_speed=150.0)


def test_the_reward_term_charges_the_overrun_once():
    w = RewardWeights.from_asset()

    def summary(**stop):
        return SimpleNamespace(emergency_stop=stop or None)

    assert stop_term(w, summary(), None) == 0.0
    ok = {"outcome": "stopped", "overrun": 0.0, "sight_distance": 100.0}
    assert stop_term(w, summary(**ok), None) == 0.0
    over = {**ok, "overrun": 10.0}
    assert stop_term(w, summary(**over), None) == pytest.approx(-0.1 * w.emergency_stop)
    far = {**ok, "overrun": 500.0}
    assert stop_term(w, summary(**far), None) == -w.emergency_stop  # capped
    never = {"outcome": "timeout", "overrun": math.inf, "sight_distance": 100.0}
    assert stop_term(w, summary(**never), None) == -w.emergency_stop
    failed = {**never, "outcome": "rollover"}
    assert stop_term(w, summary(**failed), None) == 0.0


def test_the_option_is_off_by_default_and_checked(make, roads):
    spec = roads.straight(250.0, road_class=None)
    env = make(CustomRoadEnv, spec)
    _, info = env.reset(seed=0)
    assert "emergency_stop" not in info and env.vehicle.abs is None
    with pytest.raises(ValueError, match="emergency_stop_at"):
        CustomRoadEnv(spec, emergency_stop_at="top")
    with pytest.raises(ValueError, match="emergency_stop_at"):
        CustomRoadEnv(spec, emergency_stop_at=-5.0)
    with pytest.raises(ValueError, match="anti_lock"):
        CustomRoadEnv(spec, anti_lock="yes")


def test_emergency_stop_on_an_env_drives_to_the_station_first(make, roads):
    env = make(CustomRoadEnv, roads.straight(300.0, road_class=None), initial_speed_range=(50, 50))
    env.reset(seed=0)
    r = emergency_stop(env, at_station=100.0, anti_lock=True)
    assert r["outcome"] == "stopped" and r["anti_lock"] and 100.0 <= r["station"] < 102.0
    # the built-in cruise controller sags by ~3 % in its first seconds (as in target_speed mode)
    assert r["initial_speed"] == pytest.approx(50 / 3.6, rel=0.05)
    assert env.vehicle.abs is None  # the env's setting is back
    with pytest.raises(ValueError, match="Vehicle or a truck env"):
        emergency_stop(object())


def test_abs_on_a_rough_road_with_moderate_braking_changes_nothing(make, roads):
    """The determinism test's episode (class C, pedal -0.2 ... 1) with ABS on is bit-identical
    to the default: under normal braking no wheel reaches the release slip."""
    spec = roads.straight(250.0, road_class="C")
    actions = np.random.default_rng(1).uniform(-0.2, 1.0, size=(100, 2)).astype(np.float32)
    out = []
    for anti_lock in (False, True):
        env = make(CustomRoadEnv, spec, initial_speed_range=(50, 60), anti_lock=anti_lock)
        obs, _ = env.reset(seed=3)
        run = [obs.tobytes()]
        for a in actions:
            obs, reward, term, trunc, _ = env.step(a)
            run.append((obs.tobytes(), reward))
            if term or trunc:
                break
        out.append(run)
        assert anti_lock is False or env.vehicle.abs.releases == 0
    assert out[0] == out[1]
