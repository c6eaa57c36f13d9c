"""The envs' vehicle arguments: vehicle, payload, vehicle_choices, payload_range, info."""

from __future__ import annotations

import pickle
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from truckgym.envs.downhill import CustomRoadEnv, LongDownhillEnv, RandomHighwayEnv
from truckgym.envs.vehicle.config import VehicleConfig

OBS_ENDURANCE_POWER = 24  # [kW] the observation's endurance-brake power


def test_default_vehicle_is_reported_in_info(make):
    env = make(LongDownhillEnv)
    _, info = env.reset(seed=0)
    v = info["vehicle"]
    assert v["name"] == "rigid_6x4_retarder" and v["payload"] == 1.0
    assert v["gross_mass"] == 25000.0 and v["axle_loads"] == [7000.0, 9000.0, 9000.0]
    assert v["endurance_brake"] == "retarder" and v["endurance_brake_max_power"] == 400e3
    assert v["config"] == VehicleConfig.from_preset("rigid_6x4_retarder")
    _, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert info["vehicle"]["name"] == "rigid_6x4_retarder" and "config" not in info["vehicle"]


def _check(env) -> None:
    """Gymnasium's and SB3's env checkers, every warning an error."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, skip_render_check=True)
        sb3_check_env(env, warn=True)


def test_exhaust_truck_overloaded_passes_the_checkers(make):
    env = make(LongDownhillEnv, vehicle="rigid_6x4_exhaust", payload=1.2)
    _check(env)
    _, info = env.reset(seed=1)
    cfg = VehicleConfig.from_preset("rigid_6x4_exhaust", 1.2)
    assert info["vehicle"]["gross_mass"] == pytest.approx(cfg.gross_mass)
    assert env.unwrapped.vehicle_config == cfg
    assert env.unwrapped.vehicle.truck.p.payload_fraction == 1.2


def test_a_fixed_vehicle_does_not_touch_the_rng(make):
    """Naming the default vehicle changes nothing, bit for bit."""
    a, b = make(LongDownhillEnv), make(LongDownhillEnv, vehicle="rigid_6x4_retarder", payload=1.0)
    oa, _ = a.reset(seed=3)
    ob, _ = b.reset(seed=3)
    act = np.array([0.3, -1.0], dtype=np.float32)
    for _ in range(5):
        oa, ra, *_ = a.step(act)
        ob, rb, *_ = b.step(act)
    assert np.array_equal(oa, ob) and ra == rb


def test_vehicle_and_payload_drawn_per_episode_deterministically(make):
    kw = {
        "vehicle_choices": ("rigid_6x4_exhaust", "rigid_6x4_retarder"),
        "payload_range": (0.5, 1.3),
    }
    env = make(LongDownhillEnv, **kw)
    seen = []
    for seed in range(6):
        _, info = env.reset(seed=seed)
        v = info["vehicle"]
        assert 0.5 <= v["payload"] <= 1.3
        assert env.unwrapped.vehicle.config.gross_mass == v["gross_mass"]
        seen.append((v["name"], v["payload"]))
    assert len({n for n, _ in seen}) == 2 and len({p for _, p in seen}) == 6
    again = make(LongDownhillEnv, **kw)
    assert [
        (i["vehicle"]["name"], i["vehicle"]["payload"])
        for i in (again.reset(seed=s)[1] for s in range(6))
    ] == seen


def test_the_lever_drives_an_on_off_exhaust_brake(make, roads):
    """pedal mode, a[1] the lever: level (a + 1) / 2, the exhaust brake on above 0.5."""
    env = make(
        CustomRoadEnv,
        roads.straight(800.0, road_class=None, slope=0.06),
        vehicle="rigid_6x4_exhaust",
        initial_speed_range=(60.0, 60.0),
    )
    powers = {}
    for lever in (-0.2, 0.2, 1.0):  # levels 0.4 (off), 0.6 and 1.0 (on)
        env.reset(seed=0)
        for _ in range(20):
            obs, *_ = env.step(np.array([0.0, lever], dtype=np.float32))
        powers[lever] = float(obs[OBS_ENDURANCE_POWER])
    assert powers[-0.2] == 0.0
    assert powers[0.2] == pytest.approx(powers[1.0], rel=0.05) and powers[1.0] > 20.0  # [kW]


def test_pickle_keeps_the_vehicle(make):
    env = make(RandomHighwayEnv, vehicle="rigid_6x4_exhaust", payload=0.5)
    clone = pickle.loads(pickle.dumps(env))
    try:
        assert clone.vehicle_config == env.vehicle_config
    finally:
        clone.close()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"vehicle": "rigid_8x4"}, r"vehicle must be one of"),
        ({"vehicle": 7}, r"vehicle must be a preset name"),
        ({"payload": 1.6}, r"payload must be .* \[0, 1\.5\]"),
        ({"payload": float("nan")}, r"payload must be"),
        ({"vehicle_choices": ()}, r"vehicle_choices must be a non-empty sequence"),
        ({"vehicle_choices": "rigid_6x4_exhaust"}, r"vehicle_choices must be a non-empty"),
        ({"vehicle_choices": ("rigid_6x4_exhaust", "nope")}, r"vehicle must be one of"),
        ({"payload_range": (1.0, 0.5)}, r"payload_range must be \(lo, hi\) with 0 <= lo"),
        ({"payload_range": (0.0, 2.0)}, r"payload_range must be"),
        ({"payload_range": 1.0}, r"payload_range must be \(lo, hi\)"),
    ],
)
def test_bad_vehicle_arguments_name_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        LongDownhillEnv(**kwargs)


def test_the_tractor_semitrailer_overloaded_passes_the_checkers(make):
    """The 49 t combination at payload 1.2 through both checkers, and the
    observation's size the rigid truck's (per-axle-group features)."""
    env = make(LongDownhillEnv, vehicle="tractor_semitrailer_6axle", payload=1.2)
    _check(env)
    obs, info = env.reset(seed=0)
    assert obs.shape == make(LongDownhillEnv).observation_space.shape
    v = info["vehicle"]
    assert v["gross_mass"] == pytest.approx(
        VehicleConfig.from_preset("tractor_semitrailer_6axle", 1.2).gross_mass
    )
    assert len(v["axle_loads"]) == 6 and v["endurance_brake"] == "exhaust"
    for _ in range(20):
        obs, reward, terminated, _, info = env.step(np.array([0.0, 1.0], np.float32))
    assert np.isfinite(obs).all() and np.isfinite(reward) and not terminated
