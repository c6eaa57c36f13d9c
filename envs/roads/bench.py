"""Benchmark the road library: generate a random highway, load it into PyBullet, time queries.

Reports the time to generate the road, to load it into a DIRECT PyBullet client, the resident
memory the terrain adds, the time of one ``height_normal`` / ``height`` / ``adhesion`` call for
6 points (the truck's wheels), that of ``contact`` with the numpy path and with the compiled
kernel, and the worst vertical-ray disagreement with ``height`` on the carriageway.
"""

from __future__ import annotations

import argparse
import logging
import time
import timeit

import numpy as np

from truckgym._system import rss_mb
from truckgym.envs.roads import _fast
from truckgym.envs.roads.presets import random_highway
from truckgym.envs.roads.road import Road

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--length", type=float, default=5000.0, help="road length [m]")
    parser.add_argument("--road-class", default="C", help="ISO 8608 class A-H")
    parser.add_argument("--design-speed", type=float, default=80.0, help="[km/h]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--no-visual", dest="visual", action="store_false", help="collision tiles only"
    )
    parser.add_argument("--rays", type=int, default=20000, help="ray casts for the check")
    parser.add_argument("--repeats", type=int, default=20000, help="query calls to time")


def run(
    length: float = 5000.0,
    road_class: str = "C",
    design_speed: float = 80.0,
    seed: int = 0,
    visual: bool = True,
    rays: int = 20000,
    repeats: int = 20000,
) -> dict[str, float]:
    import pybullet as p

    from truckgym.envs.roads.terrain import load_terrain, ray_heights

    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    spec = random_highway(rng, length=length, design_speed=design_speed, road_class=road_class)
    road = Road.build(spec, rng)
    t_gen = time.perf_counter() - t0

    cid = p.connect(p.DIRECT)
    try:
        m0 = rss_mb()
        t0 = time.perf_counter()
        terrain = load_terrain(road, cid, visual=visual)
        t_load = time.perf_counter() - t0
        mem = rss_mb() - m0

        q = np.random.default_rng(seed + 1)
        s = q.uniform(0.0, road.length, rays)
        hw = spec.cross_section.half_width
        d = q.uniform(-hw, hw, rays)
        x, y = road.world_xy(s, d)
        z = road.height(x, y)
        zr = ray_heights(cid, x, y, z + 2.0, z - 2.0, body_ids=terrain.body_ids)
        ray_err = float(np.nanmax(np.abs(zr - z)))
        misses = int(np.isnan(zr).sum())
        n_vertices, n_triangles = terrain.n_vertices, terrain.n_triangles
    finally:
        p.disconnect(physicsClientId=cid)

    # 6 wheel contact points of a truck in the travel lane, somewhere along the road
    s6 = np.full(6, 0.5 * road.length) + np.array([0.0, 0.0, -4.08, -4.08, -5.48, -5.48])
    d6 = spec.cross_section.lane_centre + np.array([0.92, -0.92] * 3)
    x6, y6 = road.world_xy(s6, d6)

    if _fast.AVAILABLE:
        road.contact(x6, y6, backend="numba")  # compile (or load the cached) kernel first

    def per_call(fn) -> float:
        return timeit.timeit(lambda: fn(x6, y6), number=repeats) / repeats * 1e6

    figures = {
        "length_m": float(road.length),
        "generate_s": t_gen,
        "load_s": t_load,
        "terrain_memory_mb": mem,
        "vertices": float(n_vertices),
        "triangles": float(n_triangles),
        "height_normal_us_6pts": per_call(road.height_normal),
        "height_us_6pts": per_call(road.height),
        "adhesion_us_6pts": per_call(road.adhesion),
        "station_offset_us_6pts": per_call(road.station_offset),
        "contact_us_6pts": per_call(lambda x, y: road.contact(x, y, backend="numpy")),
        "contact_numba_us_6pts": (
            per_call(lambda x, y: road.contact(x, y, backend="numba"))
            if _fast.AVAILABLE
            else float("nan")
        ),
        "ray_max_error_mm": 1e3 * ray_err,
        "ray_misses": float(misses),
    }
    for k, v in figures.items():
        log.info("%-24s %.4g", k, v)
    return figures


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
