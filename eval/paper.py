"""The seed paper's other results side by side: ``truckgym paper EXPERIMENT``.

* ``comfort`` - ride comfort vs speed without slope, class B and C (section 5.1,
  :mod:`truckgym.eval.comfort`);
* ``safety`` - r.m.s. tire forces, aligning torque, slip and roll angles per wheel vs speed and
  vs slope (section 6, :mod:`truckgym.eval.safety`);
* ``model-check`` - axle-head velocities and dominant frequencies at 40 km/h on class B
  (Table 1, :mod:`truckgym.eval.model_check`);
* ``all`` - the three with their defaults into ``OUT/comfort``, ``OUT/safety``,
  ``OUT/model-check`` and an index ``OUT/report.md``.

Every experiment drives ``--vehicle`` (a preset or a vehicle TOML; default the seed paper's kind
of truck, ``rigid_6x4_exhaust``) at ``--payload`` (fraction of the rated payload, default 1).

Each writes a Markdown report with CSV and PNG figures; the slope x speed tables are
``truckgym slope-table``.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import time

from truckgym.envs.vehicle.config import PAPER_VEHICLE
from truckgym.eval import report as rp
from truckgym.eval.runs import add_run_arguments, vehicle_config, vehicle_text

log = logging.getLogger(__name__)

EXPERIMENTS = {
    "comfort": ("truckgym.eval.comfort", "ride comfort vs speed, no slope (section 5.1)"),
    "safety": ("truckgym.eval.safety", "safety indexes per wheel vs speed and slope (section 6)"),
    "model-check": ("truckgym.eval.model_check", "axle-head velocities at 40 km/h (Table 1)"),
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="experiment", required=True, metavar="EXPERIMENT")
    for name, (module_name, help_text) in EXPERIMENTS.items():
        module = importlib.import_module(module_name)
        p = sub.add_parser(
            name,
            help=help_text,
            description=module.__doc__,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        module.add_arguments(p)
    p = sub.add_parser("all", help="all three experiments with their defaults")
    p.add_argument("--out", default="out/paper", help="output directory (one folder each)")
    add_run_arguments(p)


def run(experiment: str, **kwargs):
    """Run one experiment (its module's ``run(**kwargs)``) or ``"all"``."""
    if experiment == "all":
        return run_all(**kwargs)
    if experiment not in EXPERIMENTS:
        raise ValueError(f"experiment must be one of {[*EXPERIMENTS, 'all']}, got {experiment!r}")
    return importlib.import_module(EXPERIMENTS[experiment][0]).run(**kwargs)


def run_all(
    out: str = "out/paper",
    tire_model: str = "lugre",
    vehicle: str = PAPER_VEHICLE,
    payload: float = 1.0,
    jobs: int | None = None,
    backend: str = "local",
    address: str | None = None,
) -> dict:
    veh = vehicle_config(vehicle, payload)  # a bad vehicle or payload fails before any run
    root = rp.out_dir(out)
    results = {}
    lines = ["# The seed paper's results side by side", "", f"Truck: {vehicle_text(veh)}.", ""]
    for name, (module_name, help_text) in EXPERIMENTS.items():
        t0 = time.perf_counter()
        res = importlib.import_module(module_name).run(
            out=str(root / name),
            tire_model=tire_model,
            vehicle=vehicle,
            payload=veh.payload,
            jobs=jobs,
            backend=backend,
            address=address,
        )
        results[name] = res
        lines.append(f"- [{help_text}]({name}/report.md): {time.perf_counter() - t0:.0f} s")
    lines += ["", "The slope x speed tables (Tables 2-4) come from `truckgym slope-table`.", ""]
    index = root / "report.md"
    index.write_text("\n".join(lines))
    results["report"] = index
    return results


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
