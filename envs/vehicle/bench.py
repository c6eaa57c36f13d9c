"""Cost of one physics step of the truck and its real-time factor, per tire model.

All cases run in one process on the same straight class-C road (4 % downhill, so that the truck
stays on the carriageway without a driver): the bare multibody with no ground contact (the floor
of what any tire model can cost), each of our tire models, and the ``bullet`` baseline (Bullet's
wheel-mesh contact with the terrain). Ratios to the floor are printed next to the absolute
figures because the machine is shared and noisy.

``--vehicle`` picks the preset (default ``rigid_6x4_retarder``; ``all`` for every preset):
each vehicle gets every case, its own bare multibody included, and all the cases of all the
vehicles take turns in the same rounds, so that step costs of different vehicles compare in one
run (the tractor-semitrailer against the rigid truck: issue 13's "Speed").
"""

from __future__ import annotations

import argparse
import logging
import time

import numpy as np
import pybullet as pb

from truckgym.envs.vehicle.params import G

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from truckgym.envs.vehicle.config import DEFAULT_VEHICLE

    parser.add_argument("--steps", type=int, default=3000, help="timed physics steps per case")
    parser.add_argument("--rounds", type=int, default=10, help="interleaved timing rounds")
    parser.add_argument(
        "--hz", type=float, default=None, help="physics rate [Hz] (default: DEFAULT_PHYSICS_HZ)"
    )
    parser.add_argument("--speed", type=float, default=16.7, help="truck speed [m/s]")
    parser.add_argument(
        "--vehicle",
        default=DEFAULT_VEHICLE,
        help="preset name or vehicle TOML, or 'all' for every preset (default %(default)s)",
    )
    parser.add_argument(
        "--payload",
        type=float,
        default=1.0,
        help="fraction of the rated payload, 0-1.5 (default 1)",
    )


def _vehicles(vehicle, payload) -> list:
    from truckgym.envs.vehicle.config import DEFAULT_VEHICLE, VehicleConfig

    if vehicle is None:
        vehicle = DEFAULT_VEHICLE
    if vehicle == "all":
        return [VehicleConfig.from_preset(n, payload) for n in VehicleConfig.presets()]
    return [VehicleConfig.coerce(vehicle, payload)]


def run(
    steps: int = 3000,
    rounds: int = 10,
    hz: float | None = None,
    speed: float = 16.7,
    vehicle: str | None = None,
    payload: float = 1.0,
) -> dict[str, dict]:
    """Time every case; returns per case ``us_per_step`` (best round), ``us_median`` (median
    round), ``real_time_factor``, ``x_floor`` (ratio to the bare multibody's best round of the
    same vehicle) and ``vehicle`` (its name). The last case, ``vehicle (lugre)``, is the whole
    :class:`Vehicle` step (driveline, brakes, drag and the per-step record on top of the
    truck), what the environments call.

    ``vehicle``: a preset name or vehicle TOML at ``payload`` (default the envs' default
    vehicle, ``rigid_6x4_retarder``), or ``"all"`` for every preset.
    With one vehicle the keys are the case names; with several they are ``"<vehicle>: <case>"``
    and each record also has ``x_reference``, its step cost over the same case of the first
    vehicle (``rigid_6x4_*`` presets sort first).

    Each case has its own PyBullet client with the same terrain, and the cases take turns in
    ``rounds`` blocks of ``steps / rounds`` steps, so that a burst of load on the shared machine
    hits every case alike; the best round is the figure least disturbed by other work.
    """
    from truckgym.envs.roads import Road, straight_grade
    from truckgym.envs.roads.terrain import load_terrain
    from truckgym.envs.vehicle.truck import ALL_TIRE_MODELS, DEFAULT_PHYSICS_HZ
    from truckgym.envs.vehicle.vehicle import Controls, Vehicle

    if steps < 1 or rounds < 1:
        raise ValueError(f"steps and rounds must be >= 1, got {steps}, {rounds}")
    configs = _vehicles(vehicle, payload)  # bad names and payloads before any client
    hz = DEFAULT_PHYSICS_HZ if hz is None else hz
    road = Road.build(straight_grade(2000.0, 0.04, "C"), np.random.default_rng(0))
    pos, yaw = road.pose(100.0)
    dt = 1.0 / hz
    cases = ["bare multibody", *ALL_TIRE_MODELS, "vehicle (lugre)"]
    several = len(configs) > 1

    def key(cfg, case):
        return f"{cfg.name}: {case}" if several else case

    clients, steppers = [], {}
    try:
        for cfg in configs:
            zero = np.zeros(len(cfg.wheels))  # [N m] drive and brake torques, as arrays
            for case in cases:
                cid = pb.connect(pb.DIRECT)
                clients.append(cid)
                pb.setGravity(0, 0, -G, physicsClientId=cid)
                load_terrain(road, cid, visual=False)
                model = case if case in ALL_TIRE_MODELS else "lugre"
                # the body as the Vehicle builds it, for every case
                vehicle_ = Vehicle(cid, road, tire_model=model, dt=dt, config=cfg)
                if case == "vehicle (lugre)":
                    vehicle_.reset(pos + np.array([0, 0, 0.01]), yaw, speed)
                    coast = Controls(brake=0.05)  # [-] a light pedal: brakes, drums, driveline

                    def once(vehicle=vehicle_, coast=coast):
                        vehicle.step(coast)

                else:
                    truck = vehicle_.truck
                    truck.reset(pos + np.array([0, 0, 0.01]), yaw, speed)
                    if case == "bare multibody":
                        for link in range(-1, pb.getNumJoints(truck.body, physicsClientId=cid)):
                            pb.setCollisionFilterGroupMask(
                                truck.body, link, 0, 0, physicsClientId=cid
                            )

                        def once(cid=cid):
                            pb.stepSimulation(physicsClientId=cid)

                    else:

                        def once(truck=truck, zero=zero):
                            truck.step(zero, zero)

                for _ in range(50):  # warm-up (and numba compilation)
                    once()
                steppers[key(cfg, case)] = once
        per_round = max(1, steps // rounds)
        times: dict[str, list[float]] = {k: [] for k in steppers}
        for _ in range(rounds):
            for k, once in steppers.items():
                t0 = time.perf_counter()
                for _ in range(per_round):
                    once()
                times[k].append((time.perf_counter() - t0) / per_round)
        results: dict[str, dict] = {}
        for cfg in configs:
            for case in cases:
                best = min(times[key(cfg, case)])
                results[key(cfg, case)] = {
                    "us_per_step": best * 1e6,
                    "us_median": float(np.median(times[key(cfg, case)])) * 1e6,
                    "real_time_factor": dt / best,
                    "vehicle": cfg.name,
                }
        log.info(
            "truck physics step at %g Hz, straight class-C road, %d rounds of %d steps "
            "(best round; median in brackets)",
            hz,
            rounds,
            per_round,
        )
        for cfg in configs:
            log.info("vehicle %s (payload %g, %.1f t)", cfg.name, cfg.payload, cfg.gross_mass / 1e3)
            floor = results[key(cfg, "bare multibody")]["us_per_step"]
            for case in cases:
                r = results[key(cfg, case)]
                r["x_floor"] = r["us_per_step"] / floor
                log.info(
                    "  %-16s %8.1f us/step (%7.1f)  real-time x%6.1f  (x%.1f the bare multibody)",
                    case,
                    r["us_per_step"],
                    r["us_median"],
                    r["real_time_factor"],
                    r["x_floor"],
                )
            if "bullet" in cases and "lugre" in cases:
                ratio = (
                    results[key(cfg, "bullet")]["us_per_step"]
                    / results[key(cfg, "lugre")]["us_per_step"]
                )
                log.info("  lugre is x%.2f faster than the bullet baseline", ratio)
        if several:
            ref = configs[0]
            log.info("step cost against %s, same run (best rounds):", ref.name)
            for cfg in configs:
                for case in cases:
                    r = results[key(cfg, case)]
                    r["x_reference"] = r["us_per_step"] / results[key(ref, case)]["us_per_step"]
                log.info(
                    "  %-26s bare x%.2f  lugre x%.2f  vehicle (lugre) x%.2f",
                    cfg.name,
                    results[key(cfg, "bare multibody")]["x_reference"],
                    results[key(cfg, "lugre")]["x_reference"],
                    results[key(cfg, "vehicle (lugre)")]["x_reference"],
                )
        return results
    finally:
        for cid in clients:
            pb.disconnect(physicsClientId=cid)


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
