"""Our drums against the chained GSRS on a JTG multi-segment long downgrade.

The GSRS-like vehicle of :mod:`truckgym.eval.gsrs_compare` (the tractor-semitrailer at 80,000
lb, engine and exhaust brake, drums from 150 F, ambient 90 F) drives a JTG-conforming
multi-segment downgrade (:func:`truckgym.envs.roads.downgrade.jtg_downgrade`: steep sections
within JTG D20's maximum grade and grade length for the design speed, relief sections between
them) at constant speed under the env's cruise controller, gear held, exhaust brake first. At
the bottom of the descent the hottest drum and the mean over the drums are read and set beside
GSRS's T_f chained over the same sections (:func:`truckgym.eval.gsrs.gsrs_profile_temperature`,
each section's end temperature starting the next; lengths along the road are the station
lengths, 0.1 % shorter than along the slope at 4.5 %).

``truckgym gsrs-chained --average-grade 0.04 --height-difference 300 --speeds 40 60``.
"""

from __future__ import annotations

import argparse
import logging
import math

import numpy as np

from truckgym.eval import report as rp
from truckgym.eval.gsrs_compare_sim import VEHICLE, payload_for_weight, vehicle_config
from truckgym.eval.gsrs_model import (
    MILE,
    MPH,
    c_to_f,
    default_constants,
    f_to_c,
    gsrs_profile_temperature,
)

log = logging.getLogger(__name__)

COLUMNS = (
    "average_grade",
    "height_difference_m",
    "design_speed_kmh",
    "speed_kmh",
    "outcome",
    "descent_length_m",
    "n_sections",
    "ours_hottest_f",
    "ours_mean_f",
    "gsrs_f",
    "hottest_minus_gsrs_f",
    "mean_minus_gsrs_f",
    "sections",
)


def drive(
    average_grade: float,
    height_difference: float,
    design_speed: float,
    speed_kmh: float,
    *,
    weight_lb: float | None = None,
    t0_f: float | None = None,
    ambient_f: float | None = None,
    layout_seed: int = 0,
    vehicle: str = VEHICLE,
) -> dict:
    """One constant-speed run down a JTG multi-segment downgrade; the row (:data:`COLUMNS`).
    ``weight_lb`` [lb], ``t0_f`` [F] (the drums at the top) and ``ambient_f`` [F] default to
    GSRS's design vehicle, T_0 and ambient (``assets/eval/gsrs.toml``: 80,000 lb, 150 F, 90 F)."""
    from truckgym.agents.controllers import Cruise
    from truckgym.envs.downhill import JtgDowngradeEnv
    from truckgym.envs.roads.downgrade import gsrs_segments
    from truckgym.envs.rollout import rollout

    c = default_constants()
    weight_lb = c.max_weight if weight_lb is None else weight_lb
    t0_f = c.initial_temperature if t0_f is None else t0_f
    ambient_f = c.ambient_temperature if ambient_f is None else ambient_f
    payload = payload_for_weight(vehicle, weight_lb)
    cfg = vehicle_config(vehicle, payload, f_to_c(ambient_f))
    t0_c = f_to_c(t0_f)
    env = JtgDowngradeEnv(
        average_grade=average_grade,
        height_difference=height_difference,
        design_speed=design_speed,
        layout_seed=layout_seed,
        roughness_class=None,
        initial_speed_range=(speed_kmh, speed_kmh),
        brake_temperature_range=(t0_c, t0_c),
        action_mode="target_speed",
        vehicle=cfg,
        control_hz=5.0,
    )
    seen: dict = {}

    def on_step(obs, reward, terminated, truncated, info):
        d = info["descent"]
        if d and info["station"] >= d["end"] and "bottom" not in seen:
            seen["bottom"] = np.array(env.unwrapped.vehicle.brakes.temperature)  # [C] per drum
            return True
        return False

    try:
        env.reset(seed=layout_seed)
        spec = env.unwrapped.road.spec
        length = sum(s[1] for s in gsrs_segments(spec)) * MILE  # [m]
        max_steps = math.ceil((2.0 * (length + 1000.0) / (speed_kmh / 3.6) + 60.0) * 5.0)
        rec = rollout(
            env, Cruise(speed_kmh), on_step=on_step, seed=layout_seed, max_steps=max_steps
        )
        spec = env.unwrapped.road.spec  # the episode's road (the seed fixes the layout)
    finally:
        env.close()
    segs = gsrs_segments(spec)
    gsrs = gsrs_profile_temperature(
        segs, speed_kmh / 3.6 / MPH, weight_lb, t0_f=t0_f, ambient_f=ambient_f
    )
    bottom = seen.get("bottom")
    hot = math.nan if bottom is None else c_to_f(float(bottom.max()))
    mean = math.nan if bottom is None else c_to_f(float(bottom.mean()))
    return {
        "average_grade": average_grade,
        "height_difference_m": height_difference,
        "design_speed_kmh": design_speed,
        "speed_kmh": speed_kmh,
        "outcome": "bottom" if bottom is not None else rec.reason,
        "descent_length_m": sum(s[1] for s in segs) * MILE,
        "n_sections": len(segs),
        "ours_hottest_f": hot,
        "ours_mean_f": mean,
        "gsrs_f": float(gsrs),
        "hottest_minus_gsrs_f": hot - float(gsrs),
        "mean_minus_gsrs_f": mean - float(gsrs),
        "sections": "; ".join(f"{100 * g:.2f} % x {m * MILE:.0f} m" for g, m in segs),
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="out/gsrs-chained", help="output directory")
    parser.add_argument(
        "--average-grade",
        type=float,
        default=0.04,
        help="the descent's average grade [-] (default 0.04)",
    )
    parser.add_argument(
        "--height-difference",
        type=float,
        default=300.0,
        help="the descent's drop [m] (default 300)",
    )
    parser.add_argument(
        "--design-speed",
        type=float,
        default=80.0,
        help="JTG design speed of the layout [km/h] (default 80)",
    )
    parser.add_argument(
        "--speeds",
        type=float,
        nargs="+",
        default=[40.0, 60.0],
        help="constant speeds [km/h] (default 40 60)",
    )
    parser.add_argument("--layout-seed", type=int, default=0, help="the layout's seed")


def run(
    out: str = "out/gsrs-chained",
    *,
    average_grade: float = 0.04,
    height_difference: float = 300.0,
    design_speed: float = 80.0,
    speeds=(40.0, 60.0),
    layout_seed: int = 0,
) -> dict:
    """Drive each speed and write ``gsrs_chained.csv``; returns the rows and the path."""
    from tqdm.auto import tqdm

    from truckgym.eval.sweep import values

    speeds = values("speeds", list(speeds), 10.0, 110.0, unit="km/h")
    out_path = rp.out_dir(out)
    rows = [
        drive(average_grade, height_difference, design_speed, v, layout_seed=layout_seed)
        for v in tqdm(speeds, desc="JTG downgrade runs")
    ]
    path = rp.write_csv(out_path / "gsrs_chained.csv", rows, COLUMNS)
    for r in rows:
        log.info(
            "%g km/h: ours hottest %.0f F, mean %.0f F; chained GSRS %.0f F (%d sections)",
            r["speed_kmh"],
            r["ours_hottest_f"],
            r["ours_mean_f"],
            r["gsrs_f"],
            r["n_sections"],
        )
    return {"rows": rows, "csv": path}


__all__ = ["COLUMNS", "drive", "run"]


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
