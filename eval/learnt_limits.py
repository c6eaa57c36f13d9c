"""Learnt limits: the speed a policy chooses on each slope, against JTG D20 and the sweep.

For each slope the policy drives ``LongDownhillEnv`` (the seed paper's road with a 2000 m
descent of that slope) for every seed. A run's **settled speed** is the median of the speed
[km/h] over the control steps with the front axle in the second half of the descent (after the
policy has had the first 1000 m to settle); per slope the report gives its median and spread
over the seeds, and the failure rate (any end but the road's end, a time limit included).

Comparison with JTG: a policy **holds** design speed V on a slope when no run failed and the
median settled speed is at least V minus ``speed_tolerance``; for each JTG design speed the
policy's maximum slope is the steepest slope of the grid that it holds, provided it holds every
gentler slope too (:func:`~truckgym.eval.tables.max_slope`). Beside it: JTG's maximum grade
and, with ``--sweep slope_table.csv``, the constant-speed sweep's maximum slope (the rule of
``truckgym slope-table``); agreement = the difference in percentage points.

The model: an SB3 zip (``--model PATH``, a zip or a directory holding ``model.zip``) and its
algorithm (``--algo``); a ``vecnormalize.pkl`` beside the zip (``vecnormalize_<n>_steps.pkl``
for a checkpoint ``model_<n>_steps.zip``) is applied to the observations, and a
``config.yaml`` beside it or one folder up (``truckgym train``'s record) gives the default
algorithm and the env arguments the policy was trained with (action mode, control and physics
rate, tire model, vehicle and payload or their per-episode draws); without a config the action
mode follows the model's action space. Without ``--model`` the shipped reference policy under
``truckgym.assets/agents`` is used.

The truck: ``--vehicle`` (a preset or a vehicle TOML) and ``--payload`` (fraction of the rated
payload) override the policy's own (``vehicle_choices`` and ``payload_range`` with them: the
given value is driven in every run); without them the policy's config decides, else the env's
default vehicle at rated payload.

A policy of the long-downgrade world (``descent`` actions, a ``truckgym/LongDownhill-v1``
policy) is run per vehicle (``--vehicles``, default all three presets), payload
(``--payloads``, default 1) and grade (default 3-10 %) on a descent of ``--height-difference``
(default 300 m; the descent, H / grade, must be in [500, 40000] m), with the emergency stop at
the bottom unless ``--no-emergency-stop``: the speed and gear it holds, its endurance-brake use,
its margins per criterion and the one its choice tracks, beside the constant-speed limit of the
slope tables given with ``--sweep`` (one per vehicle), GSRS and JTG D20
(:mod:`truckgym.eval.learnt_descent`). These options need such a policy.
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from truckgym.agents.controllers import PolicyController
from truckgym.envs.scenario import INITIAL_SPEED_MAX
from truckgym.envs.vehicle.config import DEFAULT_VEHICLE
from truckgym.eval import report as rp
from truckgym.eval import sweep as sw
from truckgym.eval import tables
from truckgym.eval.arguments import (
    add_backend_arguments,
    add_slopes_argument,
    add_vehicle_arguments,
)
from truckgym.eval.backend import check_backend, run_tasks
from truckgym.eval.learnt_descent import add_descent_arguments, descent_table, run_table
from truckgym.eval.learnt_policy import (  # the policy and its truck: re-exported
    ALGOS,
    ENV_KEYS,
    Policy,
    resolve_policy,
    vehicle_note,
    with_vehicle,
)
from truckgym.eval.learnt_report import plot_limits, write_report
from truckgym.eval.sweep import DEFAULT_SLOPES

log = logging.getLogger(__name__)

DEFAULT_MAX_TIME = 600.0  # [s] the registered time limit of LongDownhill-v0 (6000 steps, 10 Hz)
RUN_COLUMNS = (
    "slope_pct",
    "seed",
    "outcome",
    "reason",
    "settled_speed_kmh",
    "mean_downhill_speed_kmh",
    "a_v",
    "max_brake_temperature_c",
    "max_ltr",
    "sim_time_s",
    "vehicle",
    "payload",
)
SLOPE_COLUMNS = (
    "slope_pct",
    "n_seeds",
    "failure_rate",
    "settled_median_kmh",
    "settled_p25_kmh",
    "settled_p75_kmh",
    "settled_min_kmh",
    "settled_max_kmh",
)


# ----------------------------------------------------------------------------- the model
_LOADED: dict = {}


def with_action_mode(policy: Policy) -> Policy:
    """Load the model here once (a bad zip or algorithm fails before any run) and, without a
    config naming it, take the env's action mode from the model's action space: (1,) is
    ``target_speed``, (2,) ``pedal``, (3,) ``descent``."""
    try:
        model = load(policy).model
    except Exception as exc:
        raise ValueError(
            f"model {policy.path!r} does not load as algo {policy.algo!r}: "
            f"{type(exc).__name__}: {exc}"
        ) from exc
    env = dict(policy.env_kwargs)
    if "action_mode" not in env:
        modes = {(1,): "target_speed", (2,): "pedal", (3,): "descent"}
        shape = tuple(model.action_space.shape or ())
        if shape not in modes:
            raise ValueError(
                f"model {policy.path!r} has the action space {model.action_space}, "
                "not one of the truckgym envs' (target_speed (1,), pedal (2,), descent (3,))"
            )
        env["action_mode"] = modes[shape]
    return dataclasses.replace(policy, env_kwargs=tuple(sorted(env.items())))


def load(policy: Policy) -> PolicyController:
    """The policy as a controller (:meth:`PolicyController.load`: the frozen observation
    statistics, the action held for the trained ``action_repeat``, clipped to the model's
    space), loaded once per process and policy."""
    kw = {
        "algo": policy.algo,
        "vecnormalize": policy.vecnormalize,
        "action_mode": dict(policy.env_kwargs).get("action_mode"),
        "action_repeat": policy.action_repeat,
        "deterministic": policy.deterministic,
    }
    key = (policy.path, *kw.values())
    if key not in _LOADED:
        _LOADED[key] = PolicyController.load(policy.path, name=policy.path, **kw)
    return _LOADED[key]


# ----------------------------------------------------------------------------- one run
@dataclass(frozen=True)
class PolicyRun:
    policy: Policy
    slope_pct: float  # [%]
    seed: int
    roughness_class: str | None
    adhesion: str | float
    max_time: float  # [s]
    initial_speed_range: tuple[float, float] | None  # [km/h] None = the env's default


def run_policy(task: PolicyRun) -> dict:
    """One episode of the policy on the slope; the run's row (``RUN_COLUMNS``)."""
    from truckgym.envs.downhill import LongDownhillEnv
    from truckgym.envs.rollout import rollout

    ctrl = load(task.policy)
    kw = dict(task.policy.env_kwargs)
    if task.initial_speed_range is not None:
        kw["initial_speed_range"] = task.initial_speed_range
    env = LongDownhillEnv(
        slope=task.slope_pct / 100.0,
        roughness_class=task.roughness_class,
        adhesion=task.adhesion,
        **kw,
    )
    settled = []  # [km/h] speeds over the second half of the descent

    def settle(obs, reward, terminated, truncated, info) -> None:
        descent = info["descent"]
        if 0.5 * (descent["start"] + descent["end"]) <= info["station"] <= descent["end"]:
            settled.append(3.6 * info["speed"])

    try:
        if env.action_space.shape != ctrl.model.action_space.shape:
            raise ValueError(
                f"model's action space {ctrl.model.action_space.shape} does not match the env's "
                f"{env.action_space.shape} (action_mode {env.action_mode!r}); the model's "
                "config.yaml should name its action_mode"
            )
        steps = math.ceil(task.max_time * env.control_hz)
        rec = rollout(env, ctrl, on_step=settle, seed=task.seed, max_steps=steps)
    finally:
        env.close()
    reason, info = rec.reason, rec.info
    m = info["metrics"]
    down = m["mean_downhill_speed"]
    veh = info.get("vehicle") or {}
    return {
        "slope_pct": task.slope_pct,
        "seed": task.seed,
        "outcome": "completed" if reason == "end" else "failed",
        "reason": reason,
        "settled_speed_kmh": float(np.median(settled)) if settled else math.nan,
        "mean_downhill_speed_kmh": math.nan if down is None else 3.6 * float(down),
        "a_v": float(m["a_v"]),
        "max_brake_temperature_c": float(m["max_brake_temperature"]),
        "max_ltr": float(m["max_ltr"]),
        "sim_time_s": float(m["time"]),
        "vehicle": veh.get("name", ""),
        "payload": veh.get("payload", math.nan),
    }


# ----------------------------------------------------------------------------- summary
def per_slope(runs: list[dict], slopes) -> list[dict]:
    out = []
    for s in slopes:
        rs = [r for r in runs if r["slope_pct"] == s]
        v = np.array([r["settled_speed_kmh"] for r in rs], dtype=float)
        v = v[np.isfinite(v)]
        q = [float(np.percentile(v, p)) if v.size else math.nan for p in (50, 25, 75, 0, 100)]
        out.append(
            {
                "slope_pct": s,
                "n_seeds": len(rs),
                "failure_rate": sum(r["outcome"] != "completed" for r in rs) / len(rs),
                "settled_median_kmh": q[0],
                "settled_p25_kmh": q[1],
                "settled_p75_kmh": q[2],
                "settled_min_kmh": q[3],
                "settled_max_kmh": q[4],
            }
        )
    return out


def policy_limits(slope_rows: list[dict], tolerance: float) -> dict[float, tables.MaxSlope]:
    """Per JTG design speed: the steepest slope the policy holds (see the module notes)."""
    jtg_rows, _ = tables.jtg_limits()
    slopes = [r["slope_pct"] for r in slope_rows]
    out = {}
    for j in jtg_rows:
        held = [
            r["failure_rate"] == 0.0 and r["settled_median_kmh"] >= j.design_speed - tolerance
            for r in slope_rows
        ]
        out[j.design_speed] = tables.max_slope(slopes, held)
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--model",
        default=None,
        help="SB3 model zip or a directory with model.zip (default: the shipped reference policy)",
    )
    parser.add_argument(
        "--algo",
        default=None,
        help=f"one of {', '.join(ALGOS)} (default: from config.yaml beside the model, else ppo)",
    )
    parser.add_argument("--out", default="out/learnt-limits", help="output directory")
    add_slopes_argument(parser)
    parser.add_argument("--seeds", type=int, default=5, help="episodes per slope (default 5)")
    parser.add_argument("--seed", type=int, default=0, help="first env seed")
    parser.add_argument("--roughness-class", default="B", help="ISO 8608 class (default B)")
    parser.add_argument("--adhesion", default="dry_asphalt", help="condition name or theta")
    parser.add_argument(
        "--initial-speed-range",
        type=float,
        nargs=2,
        default=None,
        metavar=("LO", "HI"),
        help="initial speed [km/h] (default: the env's 40-60)",
    )
    parser.add_argument(
        "--speed-tolerance",
        type=float,
        default=2.0,
        help="a policy holds V if its median settled speed >= V - this [km/h]",
    )
    parser.add_argument(
        "--max-time",
        type=float,
        default=None,
        help="time limit per episode [s] (default 600, the registered one; -v1 policy: "
        "600 s per 3720 m of road)",
    )
    add_vehicle_arguments(
        parser,
        vehicle_help="vehicle preset or TOML (default: the policy's own, else the env's default)",
        payload_help="fraction of the rated payload, 0-1.5 (default: the policy's own, else 1)",
    )
    parser.add_argument(
        "--stochastic",
        action="store_true",
        help="sample the policy's actions (default: deterministic)",
    )
    parser.add_argument(
        "--sweep",
        nargs="+",
        default=None,
        help="slope_table.csv of a `truckgym slope-table` run to compare with (-v1 policy: "
        "one per vehicle and payload, at the same --height-difference)",
    )
    parser.add_argument(
        "--comfort-limit",
        default="extremely uncomfortable",
        help="the sweep's maximum-slope rule (as slope-table's)",
    )
    add_descent_arguments(parser)
    add_backend_arguments(parser)


def run(
    model: str | None = None,
    algo: str | None = None,
    out: str = "out/learnt-limits",
    *,
    slopes=None,
    seeds: int = 5,
    seed: int = 0,
    roughness_class: str | None = "B",
    adhesion: str | float = "dry_asphalt",
    initial_speed_range=None,
    speed_tolerance: float = 2.0,
    max_time: float | None = None,
    stochastic: bool = False,
    sweep=None,
    comfort_limit="extremely uncomfortable",
    vehicle: str | None = None,
    payload: float | None = None,
    vehicles=None,
    payloads=None,
    height_difference: float | None = None,
    emergency_stop: bool = True,
    anti_lock: bool | None = None,
    tracks_tolerance: float = 0.05,
    jobs: int | None = None,
    backend: str = "local",
    address: str | None = None,
) -> dict:
    """Run the policy per slope and seed; write the CSVs, report.md and learnt_limits.png (a
    ``descent`` policy: per vehicle, payload and grade,
    :func:`~truckgym.eval.learnt_descent.run_table`)."""
    world = {"vehicles": vehicles, "payloads": payloads, "height_difference": height_difference}
    given = [k for k, v in world.items() if v is not None]
    sweeps = () if sweep is None else (sweep,) if isinstance(sweep, (str, Path)) else tuple(sweep)
    sweep = None if not sweeps else str(sweeps[0])
    v1 = {
        "vehicle": vehicle,
        "payload": payload,
        "slopes": slopes,
        "emergency_stop": emergency_stop,
        "anti_lock": anti_lock,
        "tracks_tolerance": tracks_tolerance,
        "sweep": sweeps,
        **world,
    }
    table = None if not given else descent_table(**v1)  # fails before the model loads
    slopes = sw.slope_values("slopes", DEFAULT_SLOPES if slopes is None else slopes)
    seeds = sw.positive_int("seeds", seeds)
    seed = sw.positive_int("seed", seed, 0)
    rc = sw.roughness("roughness_class", roughness_class)
    adh = sw.adhesion("adhesion", adhesion)
    tol = sw.values("speed_tolerance", [speed_tolerance], 0.0, 50.0, unit="km/h")[0]
    if max_time is not None:
        max_time = sw.values("max_time", [max_time], 0.0, 36_000.0, lo_open=True, unit="s")[0]
    if initial_speed_range is not None:
        isr = sw.values(
            "initial_speed_range",
            list(initial_speed_range)
            if initial_speed_range[0] != initial_speed_range[1]
            else [initial_speed_range[0]],
            0.0,
            INITIAL_SPEED_MAX,
            unit="km/h",
        )
        initial_speed_range = (isr[0], isr[-1])
    rule = tables.SlopeRule.named(comfort_limit)
    if vehicle is not None or payload is not None:  # fail before the model loads
        from truckgym.eval.runs import vehicle_config

        vehicle_config(
            DEFAULT_VEHICLE if vehicle is None else vehicle, 1.0 if payload is None else payload
        )
    sweep_rows = None
    if sweep is not None and not given and len(sweeps) == 1:
        p = Path(sweep)
        if not p.is_file():
            raise ValueError(f"sweep must be a slope_table.csv, got {sweep!r}: no such file")
        sweep_rows = rp.read_csv(p)
        missing = {"slope_pct", "speed_kmh", "outcome", "a_v"} - set(
            sweep_rows[0] if sweep_rows else {}
        )
        if missing:
            raise ValueError(
                f"sweep {sweep!r} is not a slope_table.csv (missing {sorted(missing)})"
            )
    policy = with_vehicle(
        resolve_policy(model, algo, deterministic=not stochastic), vehicle, payload
    )
    policy = with_action_mode(policy)
    backend, jobs = check_backend(backend, jobs, address)
    if dict(policy.env_kwargs)["action_mode"] == "descent":
        common = {"seeds": seeds, "seed": seed, "roughness_class": rc, "adhesion": adh}
        common |= {"initial_speed_range": initial_speed_range, "max_time": max_time, "rule": rule}
        table = dataclasses.replace(table or descent_table(**v1), **common)
        return run_table(
            policy, table, rp.out_dir(out), backend=backend, jobs=jobs, address=address
        )
    if given or len(sweeps) > 1:
        raise ValueError(
            f"{', '.join(given) or 'several sweep files'} need a policy of the long-downgrade "
            f"world (action_mode 'descent', a -v1 policy); this one's is "
            f"{dict(policy.env_kwargs)['action_mode']!r} (use --vehicle / --payload)"
        )
    max_time = DEFAULT_MAX_TIME if max_time is None else max_time
    out_path = rp.out_dir(out)
    tasks = [
        PolicyRun(policy, s, k, rc, adh, max_time, initial_speed_range)
        for s in slopes
        for k in range(seed, seed + seeds)
    ]
    t0 = time.perf_counter()
    runs = run_tasks(
        run_policy, tasks, backend=backend, jobs=jobs, address=address, desc="policy runs"
    )
    wall = time.perf_counter() - t0
    slope_rows = per_slope(runs, slopes)
    limits = policy_limits(slope_rows, tol)
    sweep_limits = {}
    if sweep_rows is not None:
        from truckgym.eval.slope_table import derive_max_slopes

        sweep_limits = derive_max_slopes(sweep_rows, rule)
    runs_csv = rp.write_csv(out_path / "learnt_limits_runs.csv", runs, RUN_COLUMNS)
    slopes_csv = rp.write_csv(out_path / "learnt_limits.csv", slope_rows, SLOPE_COLUMNS)
    fig = plot_limits(out_path / "learnt_limits.png", slope_rows, sweep_limits)
    rep = write_report(
        out_path / "report.md",
        policy,
        slope_rows,
        limits,
        sweep_limits,
        rule,
        tol=tol,
        rc=rc,
        adh=adh,
        seeds=seeds,
        wall=wall,
        fig=fig,
        sweep=sweep,
    )
    log.info("learnt limits: %d runs in %.0f s wall; report %s", len(runs), wall, rep)
    return {
        "runs": runs,
        "slopes": slope_rows,
        "limits": limits,
        "sweep_limits": sweep_limits,
        "csv": slopes_csv,
        "runs_csv": runs_csv,
        "report": rep,
        "figures": {"limits": fig},
        "wall_time_s": wall,
    }


__all__ = [
    "ALGOS",
    "DEFAULT_MAX_TIME",
    "DEFAULT_SLOPES",
    "ENV_KEYS",
    "RUN_COLUMNS",
    "SLOPE_COLUMNS",
    "Policy",
    "PolicyRun",
    "load",
    "per_slope",
    "policy_limits",
    "resolve_policy",
    "run",
    "run_policy",
    "vehicle_note",
    "with_action_mode",
    "with_vehicle",
]


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
