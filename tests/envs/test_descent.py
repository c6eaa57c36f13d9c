"""The long-descent driver's env: the ``descent`` action (speed, endurance-brake lever, gear
request), the ``"descent"`` observation (vehicle, remaining descent, fade), the ``-v1`` ids,
and vehicles drawn per episode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pybullet as pb
import pytest

from truckgym.envs import spec
from truckgym.envs.descent_ahead import DescentAhead
from truckgym.envs.downhill import CustomRoadEnv, LongDownhillEnv
from truckgym.envs.observation import (
    DESCENT_FEATURE_NAMES,
    FEATURE_NAMES,
    OBSERVATION_SIZES,
    Observation,
    feature_index,
)
from truckgym.envs.registration import V1_DEFAULTS, VERSIONS
from truckgym.envs.roads import Road, paper_road, random_highway, straight_grade
from truckgym.envs.roads.alignment import MAX_GRADE, GradeSection
from truckgym.envs.vehicle.urdf import urdf_file

PRESETS = ("rigid_6x4_exhaust", "rigid_6x4_retarder", "tractor_semitrailer_6axle")


# ------------------------------------------------------------------------------ the action
@pytest.mark.parametrize(
    ("a2", "band"),
    [
        (-1.0, "down"),
        (-0.34, "down"),
        (-1.0 / 3.0, "hold"),
        (0.0, "hold"),
        (0.333, "hold"),
        (1.0 / 3.0, "auto"),
        (1.0, "auto"),
    ],
)
def test_the_gear_request_has_three_bands(a2, band):
    a = spec.descent_action(np.array([0.0, -1.0, a2]))
    assert a.gear == band == spec.gear_request(a2)
    assert spec.hold_gear(band) is (band != "auto")
    assert spec.downshift(band) is (band == "down")


def test_the_descent_action_decodes_speed_and_lever_and_encodes_back():
    a = spec.descent_action(np.array([-1.0, -1.0, 1.0], np.float32))
    assert a.target * 3.6 == pytest.approx(spec.TARGET_SPEED_RANGE[0]) and a.lever == 0.0
    a = spec.descent_action([1.0, 0.0, 0.0])
    assert a.target * 3.6 == pytest.approx(spec.TARGET_SPEED_RANGE[1]) and a.lever == 0.5
    assert a.target == spec.target_speed(1.0)  # the same map as target_speed
    for v, lever, gear in ((55.0, 0.0, "auto"), (30.0, 1.0, "down"), (80.0, 0.25, "hold")):
        enc = spec.descent_action_of(v, lever, gear)
        assert enc.dtype == np.float32 and enc.shape == spec.ACTION_SHAPES["descent"]
        dec = spec.descent_action(enc)
        assert dec.target * 3.6 == pytest.approx(v, abs=1e-4)
        assert dec.lever == pytest.approx(lever, abs=1e-7) and dec.gear == gear
    assert "descent" in spec.ACTION_MODES and spec.ACTION_SHAPES["descent"] == (3,)
    with pytest.raises(ValueError, match="gear must be one of"):
        spec.descent_action_of(50.0, 0.0, "up")
    with pytest.raises(ValueError, match="lever must be in"):
        spec.descent_action_of(50.0, 1.5)


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (np.zeros(2), r"action must have shape \(3,\)"),
        (np.zeros((1, 3)), r"action must have shape \(3,\)"),
        (np.array([0.0, np.nan, 0.0]), "action must be finite and in"),
        (np.array([0.0, 0.0, np.inf]), "action must be finite and in"),
        (np.array([0.0, 1.5, 0.0]), r"action must be finite and in \[-1, 1\]"),
        (np.array([0.0, 0.0, -1.01]), r"action must be finite and in \[-1, 1\]"),
        ("down", "action must be numeric"),
    ],
)
def test_bad_descent_actions_raise_naming_the_action(action, message):
    with pytest.raises(ValueError, match=message):
        spec.descent_action(action)


def test_the_env_refuses_a_bad_descent_action_and_a_bad_observation(make):
    env = make(LongDownhillEnv, action_mode="descent")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action must be finite and in \[-1, 1\]"):
        env.step(np.array([0.0, 2.0, 0.0], np.float32))
    with pytest.raises(ValueError, match="observation must be None or one of"):
        LongDownhillEnv(observation="full")


def _drive(env, actions, seed=0):
    obs, _ = env.reset(seed=seed)
    out, rewards = [obs], []
    for a in actions:
        obs, r, term, _, _ = env.step(a)
        out.append(obs)
        rewards.append(r)
        if term:
            break
    return np.array(out), np.array(rewards)


def test_descent_with_the_lever_off_and_auto_gears_is_target_speed_bit_for_bit(make):
    """The floor 0 and ``hold_gear=False`` change nothing; the appended features change none of
    the standard ones."""
    rng = np.random.default_rng(3)
    a0 = rng.uniform(-1.0, 1.0, 40).astype(np.float32)
    ts = make(LongDownhillEnv, action_mode="target_speed")
    ds = make(LongDownhillEnv, action_mode="descent")
    obs_t, rew_t = _drive(ts, [np.array([a], np.float32) for a in a0])
    obs_d, rew_d = _drive(ds, [np.array([a, -1.0, 1.0], np.float32) for a in a0])
    assert obs_t.shape[1] == 36 and obs_d.shape[1] == 43
    assert np.array_equal(obs_t, obs_d[:, :36]) and np.array_equal(rew_t, rew_d)


def test_the_lever_is_a_floor_on_the_applied_endurance_brake(make):
    env = make(LongDownhillEnv, action_mode="descent", vehicle="rigid_6x4_retarder")
    env.reset(seed=0)
    i = feature_index("retarder")
    for lever in (1.0, 0.5):
        for _ in range(5):  # 60 km/h on the lead-in: the controller alone applies none
            obs, *_ = env.step(spec.descent_action_of(60.0, lever, "auto"))
            assert obs[i] >= np.float32(lever)


def test_the_gear_request_changes_the_engine_braking(make):
    """Measured, not assumed: down a straight 6 % from 50 km/h with a target of 80 km/h and the
    lever off, ``"auto"`` upshifts (gear 11, then 12 at 1900 rpm) and gains speed, ``"hold"``
    drops to gear 10 at once (the engine fell below 1600 rpm in 11) and stays there near
    2200 rpm, ``"down"`` takes gear 10 too and gear 9 once the engine can take it (2-3 s
    later, near 2300 rpm): each brakes harder (docs/envs.md: 68.0, 57.4 and 47.5 km/h after
    12 s)."""
    road = straight_grade(1500.0, 0.06, "B", "dry_asphalt", runout=200.0)
    ix = {n: feature_index(n) for n in ("speed", "gear", "engine_speed")}
    end = {}
    for gear in ("auto", "hold", "down"):
        env = make(
            CustomRoadEnv,
            road,
            action_mode="descent",
            vehicle="rigid_6x4_exhaust",
            initial_speed_range=(50.0, 50.0),
        )
        obs, _ = _drive(env, [spec.descent_action_of(80.0, 0.0, gear)] * 120)
        end[gear] = {k: obs[:, i] for k, i in ix.items()}
    auto, hold, down = end["auto"], end["hold"], end["down"]
    assert hold["gear"].max() < auto["gear"][-1]  # a lower gear throughout
    assert hold["engine_speed"][-60:].mean() > auto["engine_speed"][-60:].mean() + 300.0
    assert hold["speed"][-1] * 3.6 < auto["speed"][-1] * 3.6 - 5.0  # more engine braking
    assert down["gear"][-1] == hold["gear"][-1] - 1 and np.all(down["gear"] <= hold["gear"])
    assert np.all(np.diff(down["gear"]) >= -1)  # one gear at a time
    assert down["speed"][-1] * 3.6 < hold["speed"][-1] * 3.6 - 5.0


def test_down_takes_a_lower_gear_than_hold_on_the_long_downhill(make):
    """``truckgym/LongDownhill-v1`` on 7 %, held at 60 km/h with the exhaust brake on: the
    truck rolls the lead-in in ``"hold"`` (gear 11, about 1800 rpm); on the descent ``"hold"``
    keeps gear 11, and ``"down"`` then takes gear 10 within a step (about 2250 rpm) and no
    further (gear 9 would turn the engine near 2900 rpm, above the 2500 rpm limit)."""
    env = make(gym.make, "truckgym/LongDownhill-v1", slope=0.07, initial_speed_range=(60.0, 60.0))
    ix = {n: feature_index(n) for n in ("speed", "gear", "engine_speed")}
    _, info = env.reset(seed=0)
    while info["station"] < info["descent"]["start"]:
        *_, term, _, info = env.step(spec.descent_action_of(60.0, 1.0, "hold"))
        assert not term
    runs = {}
    for gear in ("hold", "down"):  # 6 s each
        rows = [env.step(spec.descent_action_of(60.0, 1.0, gear))[0] for _ in range(60)]
        runs[gear] = {k: np.array([r[i] for r in rows]) for k, i in ix.items()}
    hold, down = runs["hold"], runs["down"]
    assert np.all(hold["gear"] == 11) and np.all(down["gear"] == 10)
    assert np.all(np.abs(hold["speed"] * 3.6 - 60.0) < 4.0)  # at 60 km/h
    assert np.all(np.abs(down["speed"] * 3.6 - 60.0) < 4.0)
    assert down["engine_speed"][10:].min() > hold["engine_speed"].max() + 300.0


# ------------------------------------------------------------------------------ the features
def test_the_descent_features_have_units_and_bounds():
    obs = Observation(12, "descent")
    assert OBSERVATION_SIZES == {"standard": 36, "descent": 43}
    assert obs.names == FEATURE_NAMES + DESCENT_FEATURE_NAMES
    units = {f.name: (f.unit, f.low, f.high) for f in obs.features[36:]}
    assert units == {
        "gross_mass": ("t", 0.0, 100.0),
        "endurance_brake_capacity": ("kW", 0.0, 600.0),
        "power_to_weight": ("kW/t", 0.0, 50.0),
        "descent_distance": ("m", 0.0, 50100.0),
        "descent_grade": ("-", -MAX_GRADE, 0.0),
        "descent_length": ("m", 0.0, 50100.0),
        "brake_fade": ("-", 0.0, 1.0),
    }
    assert all(feature_index(n) == 36 + k for k, n in enumerate(DESCENT_FEATURE_NAMES))


def test_the_descent_features_are_the_vehicle_the_descent_and_the_fade(make):
    env = make(gym.make, "truckgym/LongDownhill-v1", brake_temperature_range=(300.0, 300.0))
    obs, info = env.reset(seed=0)
    assert obs.shape == (43,) and obs in env.observation_space
    f = {n: float(obs[feature_index(n)]) for n in DESCENT_FEATURE_NAMES}
    v = info["vehicle"]
    assert f["gross_mass"] == pytest.approx(v["gross_mass"] / 1000.0)
    assert f["endurance_brake_capacity"] == pytest.approx(v["endurance_brake_max_power"] / 1e3)
    assert f["power_to_weight"] == pytest.approx(v["power_to_weight"], rel=1e-6)
    # the paper road's descent: 2000 m of 6 % from the PVI at 1420 m
    assert f["descent_distance"] == pytest.approx(1420.0 - info["station"], abs=1e-3)
    assert f["descent_grade"] == pytest.approx(-0.06) and f["descent_length"] == 2000.0
    fade = env.unwrapped.vehicle.brakes.fade_factor.min()
    assert fade < 1.0 and f["brake_fade"] == pytest.approx(fade)  # 300 C drums have faded
    rng = np.random.default_rng(0)
    for _ in range(10):
        obs, r, *_ = env.step(rng.uniform(-1.0, 1.0, 3).astype(np.float32))
        assert np.all(np.isfinite(obs)) and obs in env.observation_space and np.isfinite(r)


def test_the_remaining_descent_is_read_off_the_design_profile():
    #      0-100 level, 100-300 -4 %, 300-400 -2 %, 400-500 +3 %, 500-800 -5 %
    d = DescentAhead(
        [GradeSection(*x) for x in ((100, 0.0), (200, -0.04), (100, -0.02), (100, 0.03))]
        + [GradeSection(300, -0.05)]
    )
    assert d.stretches == [(100.0, 400.0), (500.0, 800.0)]
    first = (0.04 * 200 + 0.02 * 100) / 300
    assert d.at(0.0) == pytest.approx((100.0, -first, 300.0))
    assert d.at(100.0) == pytest.approx((0.0, -first, 300.0))
    assert d.at(250.0) == pytest.approx((0.0, -(0.04 * 50 + 0.02 * 100) / 150, 150.0))
    assert d.at(350.0) == pytest.approx((0.0, -0.02, 50.0))
    assert d.at(400.0) == pytest.approx((100.0, -0.05, 300.0))  # on the climb: the next one
    assert d.at(799.0) == pytest.approx((0.0, -0.05, 1.0))
    assert d.at(800.0) == d.at(900.0) == (0.0, 0.0, 0.0)  # none left
    assert DescentAhead([GradeSection(500, 0.0)]).at(10.0) == (0.0, 0.0, 0.0)
    # the longest stretch is the road's downhill extent (info["descent"])
    for road in (
        Road.build(paper_road(0.08, "B"), np.random.default_rng(0)),
        Road.build(random_highway(np.random.default_rng(5)), np.random.default_rng(1)),
    ):
        runs = DescentAhead(road.spec.vertical).stretches
        assert max(runs, key=lambda r: r[1] - r[0]) == pytest.approx(road.downhill_extent)
        grades = [DescentAhead(road.spec.vertical).at(s)[1] for s in range(0, 5000, 37)]
        assert all(-MAX_GRADE <= g <= 0.0 for g in grades)


# ------------------------------------------------------------------------------ versions
@pytest.mark.parametrize("env_id", sorted(VERSIONS))
def test_the_v1_ids_make_and_step_with_their_new_defaults(make, env_id):
    env = make(gym.make, env_id)
    assert gym.spec(env_id).kwargs == V1_DEFAULTS and gym.spec(env_id).version == 1
    assert env.spec.max_episode_steps == gym.spec(env_id.replace("-v1", "-v0")).max_episode_steps
    u = env.unwrapped
    assert u.action_mode == "descent" and u.observation_set == "descent"
    assert env.action_space.shape == (3,) and env.observation_space.shape == (43,)
    obs, info = env.reset(seed=0)
    assert info["vehicle"]["name"] == "rigid_6x4_exhaust"
    for _ in range(3):
        obs, r, _, trunc, info = env.step(spec.descent_action_of(50.0, 1.0, "hold"))
        assert obs in env.observation_space and np.isfinite(r) and not trunc


def test_the_v0_ids_keep_their_defaults(make):
    for env_id in ("truckgym/LongDownhill-v0", "truckgym/RandomHighway-v0"):
        assert gym.spec(env_id).kwargs == {}
    env = make(gym.make, "truckgym/LongDownhill-v0")
    u = env.unwrapped
    assert (u.action_mode, u.observation_set) == ("pedal", "standard")
    assert env.action_space.shape == (2,) and env.observation_space.shape == (36,)
    assert env.reset(seed=0)[1]["vehicle"]["name"] == "rigid_6x4_retarder"
    assert make(LongDownhillEnv, action_mode="target_speed").observation_space.shape == (36,)


# ------------------------------------------------------------------------------ vehicles
def test_one_env_drives_the_three_presets_at_drawn_payloads_with_their_own_mass_matrix(make):
    """Each new vehicle gets an emptied client (``EnvWorld._empty_client``): PyBullet's cached
    inverse-dynamics model of a removed truck must not stand in for the new one's."""
    env = make(
        gym.make, "truckgym/LongDownhill-v1", vehicle_choices=PRESETS, payload_range=(0.5, 1.3)
    )
    fresh = pb.connect(pb.DIRECT)
    seen = set()
    try:
        for k in range(12):
            obs, info = env.reset(seed=k)
            truck, cfg = env.unwrapped.vehicle.truck, env.unwrapped.vehicle_config
            seen.add(cfg.name)
            assert obs[feature_index("gross_mass")] == pytest.approx(cfg.gross_mass / 1e3)
            assert 0.5 <= info["vehicle"]["payload"] <= 1.3
            n = pb.getNumJoints(truck.body, physicsClientId=env.unwrapped.client_id)
            got = pb.calculateMassMatrix(
                truck.body, [0.0] * n, physicsClientId=env.unwrapped.client_id
            )
            body = pb.loadURDF(urdf_file(truck.p), physicsClientId=fresh)
            ref = pb.calculateMassMatrix(body, [0.0] * n, physicsClientId=fresh)
            pb.resetSimulation(physicsClientId=fresh)
            assert np.array_equal(np.array(got), np.array(ref))
            assert pb.getNumBodies(physicsClientId=env.unwrapped.client_id) == 1
            env.step(spec.descent_action_of(50.0))
    finally:
        pb.disconnect(physicsClientId=fresh)
    assert seen == set(PRESETS)
