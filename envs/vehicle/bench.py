"""Cost of one physics step of the truck and its real-time factor, per tire model.

All cases run in one process on the same straight class-C road (4 % downhill, so that the truck
stays on the carriageway without a driver): the bare multibody with no ground contact (the floor
of what any tire model can cost), each of our tire models, and the ``bullet`` baseline (Bullet's
wheel-mesh contact with the terrain). Ratios to the floor are printed next to the absolute
figures because the machine is shared and noisy.
"""

from __future__ import annotations

import argparse
import logging
import time

import numpy as np
import pybullet as pb

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--steps", type=int, default=3000, help="timed physics steps per case")
    parser.add_argument("--rounds", type=int, default=10, help="interleaved timing rounds")
    parser.add_argument("--hz", type=float, default=None,
                        help="physics rate [Hz] (default: DEFAULT_PHYSICS_HZ)")  # fmt: skip
    parser.add_argument("--speed", type=float, default=16.7, help="truck speed [m/s]")


def run(
    steps: int = 3000, rounds: int = 10, hz: float | None = None, speed: float = 16.7
) -> dict[str, dict]:
    """Time every case; returns per case ``us_per_step`` (best round), ``us_median`` (median
    round), ``real_time_factor`` and ``x_floor`` (ratio to the bare multibody's best round).
    The last case, ``vehicle (lugre)``, is the whole :class:`Vehicle` step (driveline, brakes,
    drag and the per-step record on top of the truck), what the environments call.

    Each case has its own PyBullet client with the same terrain, and the cases take turns in
    ``rounds`` blocks of ``steps / rounds`` steps, so that a burst of load on the shared machine
    hits every case alike; the best round is the figure least disturbed by other work.
    """
    from truckgym.envs.roads import Road, straight_grade
    from truckgym.envs.roads.terrain import load_terrain
    from truckgym.envs.vehicle.truck import ALL_TIRE_MODELS, DEFAULT_PHYSICS_HZ, Truck
    from truckgym.envs.vehicle.vehicle import Controls, Vehicle

    if steps < 1 or rounds < 1:
        raise ValueError(f"steps and rounds must be >= 1, got {steps}, {rounds}")
    hz = DEFAULT_PHYSICS_HZ if hz is None else hz
    road = Road.build(straight_grade(2000.0, 0.04, "C"), np.random.default_rng(0))
    pos, yaw = road.pose(100.0)
    dt = 1.0 / hz
    cases = ["bare multibody", *ALL_TIRE_MODELS, "vehicle (lugre)"]
    zero = np.zeros(6)  # [N m] drive and brake torques, as arrays (what the vehicle passes)
    clients, steppers = [], {}
    try:
        for case in cases:
            cid = pb.connect(pb.DIRECT)
            clients.append(cid)
            pb.setGravity(0, 0, -9.81, physicsClientId=cid)
            load_terrain(road, cid, visual=False)
            if case == "vehicle (lugre)":
                vehicle = Vehicle(cid, road, dt=dt)
                vehicle.reset(pos + np.array([0, 0, 0.01]), yaw, speed)
                coast = Controls(brake=0.05)  # [-] a light pedal: brakes, drums, driveline

                def once(vehicle=vehicle, coast=coast):
                    vehicle.step(coast)

                for _ in range(50):
                    once()
                steppers[case] = once
                continue
            model = case if case in ALL_TIRE_MODELS else "lugre"
            truck = Truck(cid, road, tire_model=model, dt=dt)
            truck.reset(pos + np.array([0, 0, 0.01]), yaw, speed)
            if case == "bare multibody":
                for link in range(-1, pb.getNumJoints(truck.body, physicsClientId=cid)):
                    pb.setCollisionFilterGroupMask(truck.body, link, 0, 0, physicsClientId=cid)

                def once(cid=cid):
                    pb.stepSimulation(physicsClientId=cid)
            else:

                def once(truck=truck):
                    truck.step(zero, zero)

            for _ in range(50):  # warm-up (and numba compilation)
                once()
            steppers[case] = once
        per_round = max(1, steps // rounds)
        times: dict[str, list[float]] = {case: [] for case in cases}
        for _ in range(rounds):
            for case in cases:
                once = steppers[case]
                t0 = time.perf_counter()
                for _ in range(per_round):
                    once()
                times[case].append((time.perf_counter() - t0) / per_round)
        results: dict[str, dict] = {}
        for case in cases:
            best = min(times[case])
            results[case] = {
                "us_per_step": best * 1e6,
                "us_median": float(np.median(times[case])) * 1e6,
                "real_time_factor": dt / best,
            }
        floor = results["bare multibody"]["us_per_step"]
        log.info("truck physics step at %g Hz, straight class-C road, %d rounds of %d steps "
                 "(best round; median in brackets)", hz, rounds, per_round)  # fmt: skip
        for case, r in results.items():
            r["x_floor"] = r["us_per_step"] / floor
            log.info("  %-16s %8.1f us/step (%7.1f)  real-time x%6.1f  (x%.1f the bare multibody)",
                     case, r["us_per_step"], r["us_median"], r["real_time_factor"],
                     r["x_floor"])  # fmt: skip
        if "bullet" in results and "lugre" in results:
            ratio = results["bullet"]["us_per_step"] / results["lugre"]["us_per_step"]
            log.info("  lugre is x%.2f faster than the bullet baseline", ratio)
        return results
    finally:
        for cid in clients:
            pb.disconnect(physicsClientId=cid)


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
