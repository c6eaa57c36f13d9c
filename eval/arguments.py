"""Command-line arguments shared by the commands (``add_arguments`` of each subcommand).

The truck (``--vehicle``, ``--payload``: the paper's kind of truck at rated payload by default,
or a command's own default with its own help), the slope x speed grid (``--slopes``,
``--speeds``) and where the runs go (``--jobs``, ``--backend``, ``--address``); the paper
experiments' set of them is :func:`add_run_arguments`.
"""

from __future__ import annotations

import argparse

from truckgym.envs.vehicle.config import PAPER_VEHICLE


def add_vehicle_arguments(
    parser: argparse.ArgumentParser,
    *,
    vehicle_help: str,
    payload_help: str,
    vehicle: str | None = None,
    payload: float | None = None,
) -> None:
    """``--vehicle`` (a preset or a vehicle TOML) and ``--payload`` (fraction of the rated
    payload), defaults ``vehicle`` and ``payload`` (None: the command's own choice)."""
    parser.add_argument("--vehicle", default=vehicle, help=vehicle_help)
    parser.add_argument("--payload", type=float, default=payload, help=payload_help)


def add_paper_vehicle_arguments(parser: argparse.ArgumentParser) -> None:
    """``--vehicle`` and ``--payload`` defaulting to the paper's kind of truck at rated payload."""
    add_vehicle_arguments(
        parser,
        vehicle_help="vehicle preset or TOML (default %(default)s, the paper's kind)",
        payload_help="fraction of the rated payload, 0-1.5 (default 1)",
        vehicle=PAPER_VEHICLE,
        payload=1.0,
    )


def add_slopes_argument(parser: argparse.ArgumentParser) -> None:
    """``--slopes``: the descent slopes [%] (default 2 3 ... 10)."""
    parser.add_argument(
        "--slopes",
        type=float,
        nargs="+",
        default=None,
        help="descent slopes [%%] (default 2 3 ... 10)",
    )


def add_speeds_argument(parser: argparse.ArgumentParser) -> None:
    """``--speeds``: the constant speeds [km/h] (default 20 30 ... 100)."""
    parser.add_argument(
        "--speeds",
        type=float,
        nargs="+",
        default=None,
        help="constant speeds [km/h] (default 20 30 ... 100)",
    )


def add_backend_arguments(parser: argparse.ArgumentParser) -> None:
    """``--jobs``, ``--backend`` and ``--address``: local worker processes or a Ray cluster."""
    from truckgym.eval.backend import BACKENDS

    parser.add_argument("--jobs", type=int, default=None, help="local worker processes")
    parser.add_argument("--backend", default="local", choices=BACKENDS, help="local or ray")
    parser.add_argument("--address", default=None, help="Ray cluster address")


def add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The paper experiments' shared command-line arguments: the truck (``--tire-model``,
    ``--vehicle``, default the paper's kind, ``--payload``) and where the runs go (``--jobs``,
    ``--backend``, ``--address``)."""
    parser.add_argument("--tire-model", default="lugre", help="tire model of the truck")
    add_paper_vehicle_arguments(parser)
    add_backend_arguments(parser)


__all__ = [
    "add_backend_arguments",
    "add_paper_vehicle_arguments",
    "add_run_arguments",
    "add_slopes_argument",
    "add_speeds_argument",
    "add_vehicle_arguments",
]
