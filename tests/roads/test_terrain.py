"""PyBullet terrain: ray casts agree with Road.height, bodies collide, zones are coloured,
tiles stream."""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from truckgym.envs.roads import AdhesionZone, Road, paper_road, random_highway
from truckgym.envs.roads.surface import rgba_of
from truckgym.envs.roads.terrain import load_terrain, ray_heights


@pytest.fixture
def client():
    cid = p.connect(p.DIRECT)
    yield cid
    p.disconnect(physicsClientId=cid)


def _ray_errors(road, terrain, cid, n, seed, half):
    rng = np.random.default_rng(seed)
    s = rng.uniform(0.0, road.length, n)
    d = rng.uniform(-half, half, n)
    x, y = road.world_xy(s, d)
    z = road.height(x, y)
    zr = ray_heights(cid, x, y, z + 2.0, z - 2.0, body_ids=terrain.body_ids)
    assert not np.any(np.isnan(zr)), "a vertical ray missed the road"
    return zr - z


def test_rays_agree_with_height_on_the_carriageway(client):
    rng = np.random.default_rng(2)
    road = Road.build(random_highway(rng, 1500.0, 60.0, road_class="C"), rng)
    terrain = load_terrain(road, client, visual=False)
    err = _ray_errors(road, terrain, client, 6000, 0, road.spec.cross_section.half_width)
    # mesh rows on every 0.1 m profile sample, 3 cells between the tracks: the residual is the
    # bilinear twist between the tracks (< 1 mm for class C) plus float32 in Bullet
    assert np.max(np.abs(err)) < 2e-3
    # the shoulders and verges are part of the corridor too
    err_all = _ray_errors(
        road, terrain, client, 3000, 1, road.spec.cross_section.corridor_half_width - 0.01
    )
    assert np.max(np.abs(err_all)) < 2e-3


@pytest.mark.slow
@pytest.mark.isolated  # PyBullet keeps every terrain mesh: in a fork they go with it
@pytest.mark.parametrize("road_class", ["C", "D"])
def test_rays_agree_on_a_5km_road(client, road_class):
    rng = np.random.default_rng(4)
    road = Road.build(random_highway(rng, 5000.0, 80.0, road_class=road_class), rng)
    terrain = load_terrain(road, client, visual=False)
    assert len(terrain.body_ids) == 25
    err = _ray_errors(road, terrain, client, 20000, 3, road.spec.cross_section.half_width)
    assert np.max(np.abs(err)) < 2e-3


@pytest.mark.isolated  # PyBullet keeps every terrain mesh: in a fork they go with it
def test_a_box_comes_to_rest_on_the_surface(client):
    road = Road.build(paper_road(slope=0.0, road_class="B"), np.random.default_rng(0))
    load_terrain(road, client, visual=False)
    p.setGravity(0, 0, -9.81, physicsClientId=client)
    pos, yaw = road.pose(250.0)  # on the first clothoid
    half = 0.5
    box = p.createMultiBody(
        baseMass=100.0,
        baseCollisionShapeIndex=p.createCollisionShape(
            p.GEOM_BOX, halfExtents=[half] * 3, physicsClientId=client
        ),
        basePosition=[pos[0], pos[1], pos[2] + half + 0.3],
        baseOrientation=p.getQuaternionFromEuler([0, 0, yaw]),
        physicsClientId=client,
    )
    for _ in range(480):
        p.stepSimulation(physicsClientId=client)
    bp, _ = p.getBasePositionAndOrientation(box, physicsClientId=client)
    s, _d = road.station_offset(bp[0], bp[1])
    # the box sits on the (rough, cross-sloped) surface: centre about half its size above it;
    # 3 cm covers the contact margin, the 1 m footprint averaging the roughness and the tilt
    assert bp[2] - float(road.height(bp[0], bp[1])) == pytest.approx(half, abs=0.03)
    assert abs(float(s) - 250.0) < 0.2


@pytest.mark.isolated  # PyBullet keeps every terrain mesh: in a fork they go with it
def test_adhesion_zones_are_coloured(client):
    spec = paper_road(road_class="B", zones=(AdhesionZone(300.0, 420.0, "ice"),))
    road = Road.build(spec, np.random.default_rng(0))
    terrain = load_terrain(road, client, tile_length=200.0)
    colours = set()
    for b in terrain.body_ids + terrain.visual_body_ids:
        for vs in p.getVisualShapeData(b, physicsClientId=client):
            colours.add(tuple(round(c, 3) for c in vs[7]))
    for cond in ("dry_asphalt", "grass", "ice"):
        assert tuple(round(c, 3) for c in rgba_of(cond)) in colours
    # the ice sits in tiles 1 and 2 only: 3 visual groups there, 2 elsewhere
    groups = {k: 1 + len(v[2]) for k, v in terrain.tiles.items()}
    assert groups[1] == groups[2] == 3 and groups[0] == groups[3] == 2


def test_streaming_window_keeps_few_tiles(client):
    rng = np.random.default_rng(1)
    road = Road.build(random_highway(rng, 3000.0, road_class="C"), rng)
    terrain = load_terrain(road, client, tile_length=200.0, visual=False, window=(100.0, 300.0))
    for s in np.arange(0.0, 3000.0, 150.0):
        terrain.update(s)
        loaded = sorted(terrain.tiles)
        assert len(loaded) <= 4
        assert int(s // 200.0) in loaded
        assert p.getNumBodies(physicsClientId=client) == len(loaded)
    terrain.remove()
    assert p.getNumBodies(physicsClientId=client) == 0


def test_bad_terrain_arguments(client):
    road = Road.build(paper_road(road_class=None), np.random.default_rng(0))
    with pytest.raises(ValueError, match="tile_length"):
        load_terrain(road, client, tile_length=5.0)
    with pytest.raises(ValueError, match="track_cells"):
        load_terrain(road, client, track_cells=0)
    with pytest.raises(ValueError, match="physics_client_id"):
        load_terrain(road, 12345)
