"""Every benchmark in one run, as one Markdown table of ratios (``truckgym bench-all``).

The figures that matter are ratios measured in the same run: the same machine kind has run the
same benchmark 2.4x apart on different days, so a ratio to a floor measured beside it is what
can be compared across machines and moments. The table gives, with its target:

* the vehicle step of each tire model over the bare multibody step (``bench-vehicle``);
* the env step over its floor: the physics steps per env step times the bare multibody step of
  the same vehicle, in the same run (``bench-env``, ``LongDownhill-v0``, LuGre, 10 Hz);
* a SubprocVecEnv of 2 over one env;
* the wall time of ``slope-table --quick`` (and, with ``full``, of the 81-cell grid), each in
  a fresh process, so that what PyBullet keeps of the terrains goes with it.

The header names the core count and the load average at the start: on a busy machine the
absolute figures inflate, the ratios much less. CI does not run this.
"""

from __future__ import annotations

import argparse
import logging
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

log = logging.getLogger(__name__)

#: issue targets, as (ratio name, bound, "max" or "min")
TARGETS = {
    "vehicle step (lugre, whole) / bare": (2.5, "max"),
    "lugre_lumped / lugre": (1.5, "max"),
    "magic_formula / lugre": (1.5, "max"),
    "env step / floor": (3.0, "max"),
    "SubprocVecEnv of 2 / one env": (1.7, "min"),
    "slope-table --quick wall [s]": (60.0, "max"),
    "slope-table full grid wall [s]": (180.0, "max"),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="out/bench-all.md", help="Markdown file to write")
    parser.add_argument(
        "--steps", type=int, default=3000, help="physics steps per vehicle case (bench-vehicle)"
    )
    parser.add_argument("--env-steps", type=int, default=2000, help="env steps (bench-env)")
    parser.add_argument(
        "--no-slope-table", action="store_true", help="skip the slope-table wall times"
    )
    parser.add_argument(
        "--full", action="store_true", help="also time the full 81-cell slope table"
    )


def _timed_command(args: list[str]) -> float:
    """Wall time [s] of ``python -m truckgym.cli <args>`` in a fresh process."""
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "truckgym.cli", *args, "-q"], check=True)
    return time.perf_counter() - t0


def _verdict(name: str, value: float) -> str:
    if name not in TARGETS:
        return ""
    bound, kind = TARGETS[name]
    ok = value <= bound if kind == "max" else value >= bound
    return f"{'<=' if kind == 'max' else '>='} {bound:g}: {'met' if ok else 'not met'}"


def run(
    out: str = "out/bench-all.md",
    steps: int = 3000,
    env_steps: int = 2000,
    no_slope_table: bool = False,
    full: bool = False,
) -> dict:
    """Run the benchmarks; write and return the table's rows ``{name: (value, verdict)}``."""
    from truckgym.envs import bench as env_bench
    from truckgym.envs.vehicle import bench as vehicle_bench

    if steps < 10 or env_steps < 10:
        raise ValueError(f"steps and env_steps must be >= 10, got {steps}, {env_steps}")
    cores, load = os.cpu_count(), os.getloadavg()
    t_start = time.perf_counter()
    veh = vehicle_bench.run(steps=steps)
    env = env_bench.run(steps=env_steps, vec_steps=max(100, env_steps // 4), resets=0)
    bare = veh["bare multibody"]["us_per_step"]  # [us]
    lugre = veh["lugre"]["us_per_step"]  # [us]
    single = env["single"]
    floor = single["physics_steps_per_env_step"] * bare  # [us] per env step
    rows = {
        "bare multibody step [us]": bare,
        "lugre / bare": lugre / bare,
        "vehicle step (lugre, whole) / bare": veh["vehicle (lugre)"]["us_per_step"] / bare,
        "lugre_lumped / lugre": veh["lugre_lumped"]["us_per_step"] / lugre,
        "magic_formula / lugre": veh["magic_formula"]["us_per_step"] / lugre,
        "bullet / lugre": veh["bullet"]["us_per_step"] / lugre,
        "env step [us]": single["us_per_step"],
        "env step / floor": single["us_per_step"] / floor,
        # best round over best round (the vector env's rounds are timed like the one env's)
        "SubprocVecEnv of 2 / one env": env["vec2_steps_per_s"] / single["steps_per_s"],
        "SubprocVecEnv of 2 / one env, median rounds": env["vec2_steps_per_s_median"]
        / single["steps_per_s_median"],
    }
    if not no_slope_table:
        with tempfile.TemporaryDirectory() as tmp:
            rows["slope-table --quick wall [s]"] = _timed_command(
                ["slope-table", "--quick", "--out", str(Path(tmp) / "quick")]
            )
            if full:
                rows["slope-table full grid wall [s]"] = _timed_command(
                    ["slope-table", "--out", str(Path(tmp) / "full")]
                )
    table = {k: (v, _verdict(k, v)) for k, v in rows.items()}
    lines = [
        "# truckgym bench-all",
        "",
        f"{cores} cores; load average {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} (1 / 5 / 15 "
        f"min) at the start; {time.perf_counter() - t_start:.0f} s in all.",
        "",
        "| figure | value | target |",
        "|---|---|---|",
        *(f"| {k} | {v:.3g} | {verdict} |" for k, (v, verdict) in table.items()),
        "",
    ]
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines))
    print("\n".join(lines))  # the table is the command's output
    log.info("wrote %s", path)
    return table


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
