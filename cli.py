"""The ``truckgym`` console script.

Every subcommand lives in a module that exposes ``add_arguments(parser)`` and ``run(**kwargs)``;
the same module runs as ``python -m <module>`` through :func:`module_main`, and tests call
``run(**kwargs)`` directly. Later issues add their subcommands to :data:`COMMANDS`.
"""

from __future__ import annotations

import argparse
import importlib
import logging
from collections.abc import Sequence

# name -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "tire-plots": (
        "truckgym.envs.tires.plots",
        "write the Stribeck, hysteresis and LuGre-vs-Magic-Formula plots (PNG)",
    ),
    "bench-tires": (
        "truckgym.envs.tires.bench",
        "time one call of each tire model for 6 tires",
    ),
    "bench-roads": (
        "truckgym.envs.roads.bench",
        "time generating and loading a 5 km class-C road and the per-step road queries",
    ),
    "bench-vehicle": (
        "truckgym.envs.vehicle.bench",
        "cost per physics step and real-time factor of the truck for every tire model",
    ),
    "urdf": (
        "truckgym.envs.vehicle.urdf",
        "write the URDF generated for a vehicle (preset or TOML) at a payload",
    ),
    "metric-plots": (
        "truckgym.envs.metrics.plots",
        "plot the ISO 2631-1 weightings and the digital filters' error curves (PNG)",
    ),
    "bench-metrics": (
        "truckgym.envs.metrics.bench",
        "time the streaming ISO 2631 comfort meter and the safety accumulator",
    ),
    "bench-env": (
        "truckgym.envs.bench",
        "env steps per second (one env, SubprocVecEnv of 2), cost per part, reset time, memory",
    ),
    "bench-all": (
        "truckgym.bench_all",
        "every benchmark in one run: one Markdown table of the speed ratios and their targets",
    ),
    "record": (
        "truckgym.envs.record",
        "record an episode of an environment to an animated GIF (chase camera, headless)",
    ),
    "slope-table": (
        "truckgym.eval.slope_table",
        "slope x speed sweep at constant speed: the paper's Tables 2 and 4 beside JTG D20",
    ),
    "paper": (
        "truckgym.eval.paper",
        "the seed paper's other results side by side: comfort, safety, model-check, all",
    ),
    "learnt-limits": (
        "truckgym.eval.learnt_limits",
        "the speed a policy settles at on each slope, against JTG D20 and the sweep",
    ),
    "gsrs": (
        "truckgym.eval.gsrs",
        "FHWA GSRS peer model: weight-specific safe descent speeds of a downgrade (US units)",
    ),
    "gsrs-compare": (
        "truckgym.eval.gsrs_compare",
        "our drum temperatures down constant grades beside GSRS's T_f, the difference by mechanism",
    ),
    "gsrs-chained": (
        "truckgym.eval.gsrs_chained",
        "our drums against the chained GSRS on a JTG multi-segment long downgrade",
    ),
    "r13": (
        "truckgym.eval.r13",
        "UN ECE R13 Type II and II-A downhill tests of each vehicle: endurance brake, drums",
    ),
    "train": (
        "truckgym.agents.train",
        "train an SB3 agent (ppo, sac, td3) from the packaged hyperparameters; checkpoints, eval",
    ),
    "benchmark": (
        "truckgym.agents.benchmark",
        "run controllers on a seeded scenario suite: Markdown table, CSV and plot",
    ),
    "publish-reference": (
        "truckgym.agents.reference",
        "ship the best-on-validation seed of several training runs, with every seed's logs",
    ),
    "speed-profile": (
        "truckgym.eval.speed_profile",
        "truck speed-limit signs along a road file (.xodr, .csv), checked by a drive obeying them",
    ),
}


def _configure_logging(verbose: int) -> None:
    level = logging.WARNING if verbose < 0 else logging.INFO if verbose == 0 else logging.DEBUG
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")


def _add_common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    parser.add_argument("-q", "--quiet", action="store_true", help="warnings and errors only")


def _run_parsed(module, args: argparse.Namespace) -> object:
    kwargs = vars(args).copy()
    verbose = -1 if kwargs.pop("quiet", False) else kwargs.pop("verbose", 0)
    kwargs.pop("verbose", None)
    kwargs.pop("command", None)
    _configure_logging(verbose)
    return module.run(**kwargs)


def module_main(module_name: str, argv: Sequence[str] | None = None) -> int:
    """Entry point for ``python -m <module_name>``."""
    module = importlib.import_module(module_name)
    parser = argparse.ArgumentParser(prog=f"python -m {module_name}", description=module.__doc__)
    module.add_arguments(parser)
    _add_common(parser)
    _run_parsed(module, parser.parse_args(argv))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="truckgym", description=__doc__.splitlines()[0])
    from truckgym import __version__

    parser.add_argument("--version", action="version", version=f"truckgym {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module_name, help_text) in COMMANDS.items():
        module = importlib.import_module(module_name)
        p = sub.add_parser(name, help=help_text, description=module.__doc__)
        module.add_arguments(p)
        _add_common(p)
        p.set_defaults(_module=module_name)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    module = importlib.import_module(args.__dict__.pop("_module"))
    _run_parsed(module, args)
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
