"""Reset: cheap reuse of the road and truck, rebuilds without leaking bodies, one client each."""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from truckgym.envs.downhill import CustomRoadEnv, LongDownhillEnv


def test_the_road_and_truck_are_reused_while_the_scenario_is_unchanged(make):
    env = make(LongDownhillEnv)
    env.reset(seed=0)
    road, truck = env.road, env.vehicle.truck.body
    for _ in range(3):
        env.step(np.array([0.5, 0.0], dtype=np.float32))
        env.reset()
        assert env.road is road and env.vehicle.truck.body == truck
    assert pb.getNumBodies(physicsClientId=env.client_id) == 1  # no terrain with our tires


@pytest.mark.isolated  # PyBullet keeps every terrain mesh: in a fork they go with it
def test_a_new_scenario_rebuilds_the_road_and_leaks_no_bodies(make):
    # a frame needs the visual terrain, so every rebuild replaces its tiles (at the first
    # render of the new road). Few rebuilds: PyBullet keeps the memory of every mesh it was
    # given (~120 MB per paper road).
    env = make(LongDownhillEnv, slope_range=(0.03, 0.09), render_mode="rgb_array")
    env.reset(seed=0)
    env.render()
    cid = env.client_id
    counts, roads = [pb.getNumBodies(physicsClientId=cid)], {id(env.road)}
    for _ in range(2):
        env.step(np.array([0.5, 0.0], dtype=np.float32))
        env.reset()
        env.render()
        roads.add(id(env.road))
        counts.append(pb.getNumBodies(physicsClientId=cid))
    assert len(roads) == 3  # a new road every episode
    assert counts[0] > 1 and len(set(counts)) == 1, counts  # the same bodies every time


@pytest.mark.isolated  # PyBullet keeps every terrain mesh: in a fork they go with it
def test_bullet_tires_get_a_collision_terrain_that_is_replaced_too(make):
    env = make(LongDownhillEnv, tire_model="bullet", slope_range=(0.03, 0.09))
    env.reset(seed=0)
    n0 = pb.getNumBodies(physicsClientId=env.client_id)
    assert n0 > 1  # truck and terrain tiles
    env.reset()
    assert pb.getNumBodies(physicsClientId=env.client_id) == n0


def test_each_env_owns_its_client_and_close_disconnects_it(make, roads):
    a = make(LongDownhillEnv)
    b = make(CustomRoadEnv, roads.straight())
    cid = a.client_id
    assert cid != b.client_id and pb.isConnected(physicsClientId=cid)
    a.close()
    assert not pb.isConnected(physicsClientId=cid) and a.client_id is None
    a.close()  # twice is fine
    b.reset(seed=0)  # the other env is unaffected
    b.step(np.zeros(2, dtype=np.float32))


def test_the_starting_state_is_documented(make):
    env = make(LongDownhillEnv, initial_speed_range=(40.0, 60.0))
    speeds = []
    for seed in range(5):
        obs, info = env.reset(seed=seed)
        speeds.append(obs[0] * 3.6)
        assert abs(obs[29]) < 0.05  # [m] on the lane centre
        assert obs[32] > env.road.length - 25.0  # [m] at the start of the road
        assert np.all(np.abs(obs[21:24] - 20.0) < 0.5)  # [C] drums at ambient
        assert info["termination"] is None and info["metrics"]["time"] == 0.0
    assert min(speeds) > 39.0 and max(speeds) < 60.0 and np.std(speeds) > 1.0  # drawn
