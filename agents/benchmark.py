"""Benchmark controllers on a seeded scenario suite (``truckgym benchmark``).

``truckgym benchmark --controllers cruise:60,jtg,gsrs,ppo --suite standard --out DIR`` drives
every controller through every scenario of the suite (``assets/agents/suites.yaml``, or a YAML
file of the same shape): the same env arguments and reset seed for all, so they meet the same
road, roughness profile and initial speed. Episodes run in parallel over ``--jobs`` processes,
with a progress bar. Written to ``DIR``:

* ``episodes.csv`` - one row per (controller, scenario): return, end reason, travel time, mean
  speed, seat a_w (z) and a_v, max axle LTR, max sideslip, max brake temperature, ...;
* ``summary.csv`` and ``summary.md`` - one row per controller, the same numbers formatted the
  same way: completion rate, mean return, mean speed, travel time (completed episodes), cab
  a_w and a_v, max LTR, max brake temperature, failures by reason and time-limit truncations;
* ``benchmark.png`` - return, speed and brake temperature against the slope, a_v by class.

``--vehicle`` (a preset or a vehicle TOML) and ``--payload`` (fraction of the rated payload)
override every scenario's own vehicle and payload (a given vehicle replaces a scenario's
``vehicle_choices``, a given payload its ``payload_range``); by default each scenario drives its
own (the envs' default vehicle unless the suite names one).

Controllers are specs (:func:`truckgym.agents.controllers.make_controller`): ``cruise:60``,
``cruise_pedal:60``, ``jtg``, ``gsrs``, ``ppo`` (the shipped reference policy),
``sb3:<model.zip>``, or any ``package.module:Class[:args]``.
"""

from __future__ import annotations

import argparse
import copy
import csv
import itertools
import logging
import math
import multiprocessing as mp
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from tqdm import tqdm

from truckgym.envs.episode import FAILURES
from truckgym.envs.vehicle.config import DEFAULT_VEHICLE, VehicleConfig

log = logging.getLogger(__name__)
SUITES_ASSET = "agents/suites.yaml"
DEFAULT_CONTROLLERS = "cruise:60,jtg,gsrs,ppo"

#: summary columns: (CSV name, Markdown header, format)
COLUMNS = (
    ("controller", "controller", "{}"),
    ("episodes", "episodes", "{:d}"),
    ("completion_rate", "completed [%]", "{:.1f}"),
    ("mean_return", "mean return", "{:.2f}"),
    ("mean_speed_kmh", "mean speed [km/h]", "{:.1f}"),
    ("travel_time_s", "travel time [s]", "{:.1f}"),
    ("a_w_z", "cab a_w z [m/s^2]", "{:.3f}"),
    ("a_v", "cab a_v [m/s^2]", "{:.3f}"),
    ("max_ltr", "max LTR", "{:.3f}"),
    ("max_brake_temperature", "max brake T [C]", "{:.1f}"),
    ("failures", "failures", "{}"),
    ("time_limit", "time limit", "{:d}"),
)


@dataclass(frozen=True)
class Scenario:
    """One seeded episode setting of a suite."""

    index: int
    env: str  # registered id
    kwargs: dict = field(default_factory=dict)  # env arguments (and max_episode_steps)
    seed: int = 0

    @property
    def label(self) -> str:
        short = {"roughness_class": "class", "adhesion": "", "slope": "slope"}
        parts = []
        for k, v in self.kwargs.items():
            if k == "max_episode_steps":
                continue
            if k == "slope":
                v = f"{100 * float(v):g}%"
            name = short.get(k, k)
            parts.append(f"{name} {v}" if name else str(v).replace("_asphalt", ""))
        return f"{self.env.split('/')[-1]} " + ", ".join(parts)


def with_vehicle(
    sc: Scenario, vehicle: str | None = None, payload: float | None = None
) -> Scenario:
    """``sc`` driving ``vehicle`` at ``payload`` (None: the scenario's own); a given vehicle
    replaces the scenario's ``vehicle_choices``, a given payload its ``payload_range``."""
    kw = dict(sc.kwargs)
    if vehicle is not None:
        kw.pop("vehicle_choices", None)
        kw["vehicle"] = vehicle
    if payload is not None:
        kw.pop("payload_range", None)
        kw["payload"] = payload
    return Scenario(sc.index, sc.env, kw, sc.seed)


def load_suite(suite: str) -> list[Scenario]:
    """The scenarios of a named suite of ``assets/agents/suites.yaml`` or of a YAML file;
    ``ValueError`` naming an unknown suite or a missing file."""
    from truckgym.assets import asset

    doc = yaml.safe_load(asset(SUITES_ASSET).read_text())
    if suite in doc:
        spec, source = doc[suite], f"{SUITES_ASSET}:{suite}"
    elif suite.endswith((".yaml", ".yml")):
        path = Path(suite)
        if not path.is_file():
            raise ValueError(f"suite file {suite!r} does not exist")
        spec, source = yaml.safe_load(path.read_text()), suite
    else:
        raise ValueError(f"unknown suite {suite!r}: choose one of {sorted(doc)} or a YAML file")
    if not isinstance(spec, dict) or not isinstance(spec.get("groups"), list):
        raise ValueError(f"suite {source!r} must be a mapping with a 'groups' list")
    seed = int(spec.get("seed", 0))
    out: list[Scenario] = []
    for g in spec["groups"]:
        unknown = sorted(set(g) - {"env", "kwargs", "grid"})
        if unknown or "env" not in g:
            raise ValueError(
                f"suite {source!r}: each group needs 'env' (and may have 'kwargs', "
                f"'grid'), got keys {sorted(g)}"
            )
        grid = g.get("grid") or {}
        keys = list(grid)
        for values in itertools.product(*(grid[k] for k in keys)):
            kw = dict(zip(keys, values, strict=True))
            kw.update(copy.deepcopy(g.get("kwargs") or {}))
            out.append(Scenario(len(out), g["env"], kw, seed + len(out)))
    if not out:
        raise ValueError(f"suite {source!r} has no scenario")
    return out


# ------------------------------------------------------------------------------ episodes
_CACHE: dict = {"controllers": {}, "envs": {}}
#: envs kept per process: the work is ordered scenario by scenario, so consecutive episodes
#: share the scenario; one env per action mode is enough
_ENV_CACHE_SIZE = 2


def _controller(spec: str):
    from truckgym.agents.controllers import make_controller

    c = _CACHE["controllers"].get(spec)
    if c is None:
        c = _CACHE["controllers"][spec] = make_controller(spec)
    return c


def _env(sc: Scenario, action_mode: str):
    import gymnasium as gym

    import truckgym  # noqa: F401 - registers the ids

    key = (sc.env, repr(sorted(sc.kwargs.items())), action_mode)
    envs = _CACHE["envs"]
    env = envs.pop(key, None)
    if env is None:
        env = gym.make(sc.env, action_mode=action_mode, **sc.kwargs)
    envs[key] = env  # most recently used last
    while len(envs) > _ENV_CACHE_SIZE:  # each env holds a PyBullet client and its road
        envs.pop(next(iter(envs))).close()
    return env


def _close_envs() -> None:
    for env in _CACHE["envs"].values():
        env.close()
    _CACHE["envs"].clear()


def run_episode(spec: str, sc: Scenario) -> dict:
    """One episode of controller ``spec`` on scenario ``sc``: the row of ``episodes.csv``."""
    from truckgym.envs.rollout import rollout

    ctrl = _controller(spec)
    env = _env(sc, ctrl.action_mode)
    if hasattr(ctrl, "check_spaces"):
        ctrl.check_spaces(env.observation_space, env.action_space)
    rec = rollout(env, ctrl, seed=sc.seed)
    info, m, reason = rec.info, rec.metrics, rec.reason

    def km(v):
        return float("nan") if v is None else 3.6 * float(v)

    return {
        "controller": spec,
        "scenario": sc.index,
        "label": sc.label,
        "env": sc.env,
        "slope": sc.kwargs.get("slope", ""),
        "roughness_class": sc.kwargs.get("roughness_class", ""),
        "adhesion": sc.kwargs.get("adhesion", ""),
        "vehicle": info["vehicle"]["name"],
        "payload": float(info["vehicle"]["payload"]),
        "seed": sc.seed,
        "return": rec.episode_return,
        "steps": rec.steps,
        "end": reason,
        "completed": int(reason == "end"),
        "travel_time_s": float(m["time"]),
        "distance_m": float(m["distance"]),
        "mean_speed_kmh": km(m["mean_speed"]),
        "mean_downhill_speed_kmh": km(m["mean_downhill_speed"]),
        "max_speed_kmh": km(m["max_speed"]),
        "a_w_x": float(m["a_w"][0]),
        "a_w_y": float(m["a_w"][1]),
        "a_w_z": float(m["a_w"][2]),
        "a_v": float(m["a_v"]),
        "comfort_label": m["comfort_label"],
        "max_ltr": float(max(m["max_ltr_axle"])),
        "max_sideslip_deg": math.degrees(float(m["max_sideslip"])),
        "max_brake_temperature": float(m["max_brake_temperature"]),
        "wall_s": rec.wall_time,
    }


def _job(args: tuple[str, Scenario]) -> dict:
    return run_episode(*args)


# ------------------------------------------------------------------------------ summary
def summarise(rows: list[dict], controllers: list[str]) -> list[dict]:
    """One summary row per controller (raw numbers; :func:`format_row` formats them)."""
    out = []
    for spec in controllers:
        mine = [r for r in rows if r["controller"] == spec]
        done = [r for r in mine if r["completed"]]
        fails = {k: sum(r["end"] == k for r in mine) for k in FAILURES}
        out.append(
            {
                "controller": spec,
                "episodes": len(mine),
                "completion_rate": 100.0 * len(done) / len(mine),
                "mean_return": float(np.mean([r["return"] for r in mine])),
                "mean_speed_kmh": float(np.mean([r["mean_speed_kmh"] for r in mine])),
                "travel_time_s": (
                    float(np.mean([r["travel_time_s"] for r in done])) if done else float("nan")
                ),
                "a_w_z": float(np.mean([r["a_w_z"] for r in mine])),
                "a_v": float(np.mean([r["a_v"] for r in mine])),
                "max_ltr": float(max(r["max_ltr"] for r in mine)),
                "max_brake_temperature": float(max(r["max_brake_temperature"] for r in mine)),
                "failures": ", ".join(f"{k} {n}" for k, n in fails.items() if n) or "-",
                "time_limit": sum(r["end"] == "time_limit" for r in mine),
            }
        )
    return out


def _vehicles(rows: list[dict]) -> str:
    """The vehicles the episodes drove, each with its payload (or payload range)."""
    out = []
    for name in sorted({r["vehicle"] for r in rows}):
        f = [r["payload"] for r in rows if r["vehicle"] == name]
        lo, hi = min(f), max(f)
        out.append(f"`{name}` at payload {lo:g}" + (f"-{hi:g}" if hi > lo else ""))
    return ", ".join(out)


def format_row(row: dict) -> dict[str, str]:
    return {name: fmt.format(row[name]) for name, _, fmt in COLUMNS}


def markdown_table(summary: list[dict]) -> str:
    head = [h for _, h, _ in COLUMNS]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in summary:
        f = format_row(row)
        lines.append("| " + " | ".join(f[name] for name, _, _ in COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def _write_csv(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def plot(rows: list[dict], controllers: list[str], path: Path) -> Path:
    """Return, mean speed and max brake temperature against the slope (LongDownhill
    scenarios, mean over classes and surfaces), seat a_v by roughness class (all)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10.0, 7.0), dpi=100)
    panels = (
        ("return", "episode return"),
        ("mean_speed_kmh", "mean speed [km/h]"),
        ("max_brake_temperature", "max brake temperature [C]"),
    )
    sloped = [r for r in rows if r["slope"] != ""]
    for ax, (key, ylabel) in zip(axes.flat[:3], panels, strict=True):
        for c in controllers:
            mine = [r for r in sloped if r["controller"] == c]
            slopes = sorted({float(r["slope"]) for r in mine})
            ys = [np.mean([r[key] for r in mine if float(r["slope"]) == s]) for s in slopes]
            ax.plot([100 * s for s in slopes], ys, "o-", label=c)
        ax.set_xlabel("descent slope [%] (LongDownhill)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    ax = axes.flat[3]
    classes = sorted({r["roughness_class"] for r in rows if r["roughness_class"] != ""})
    width = 0.8 / max(1, len(controllers))
    for i, c in enumerate(controllers):
        ys = [
            np.mean([r["a_v"] for r in rows if r["controller"] == c and r["roughness_class"] == k])
            for k in classes
        ]
        ax.bar(np.arange(len(classes)) + i * width, ys, width, label=c)
    ax.set_xticks(np.arange(len(classes)) + 0.4 - width / 2, classes)
    ax.set_xlabel("ISO 8608 class (all scenarios)")
    ax.set_ylabel("seat a_v [m/s^2]")
    ax.grid(alpha=0.3, axis="y")
    axes.flat[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


# ------------------------------------------------------------------------------ CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    from truckgym.eval.arguments import add_vehicle_arguments  # shared with eval's commands

    parser.add_argument(
        "--controllers",
        default=DEFAULT_CONTROLLERS,
        help="comma-separated controller specs (cruise:60, cruise_pedal:60, jtg, "
        "gsrs, ppo, sb3:<zip>, module:Class[:args])",
    )
    parser.add_argument(
        "--suite", default="standard", help="suite name in assets/agents/suites.yaml or a YAML file"
    )
    parser.add_argument("--quick", action="store_true", help="the two-scenario 'quick' suite")
    parser.add_argument(
        "--max-steps", type=int, default=None, help="cap every episode at this many control steps"
    )
    add_vehicle_arguments(
        parser,
        vehicle_help="vehicle preset or TOML for every scenario (default: each scenario's own)",
        payload_help="fraction of the rated payload, 0-1.5, for every scenario "
        "(default: each scenario's own)",
    )
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (1: in process)")
    parser.add_argument("--out", default="out/benchmark", help="output directory")
    parser.add_argument(
        "--no-progress", dest="progress", action="store_false", help="no progress bar"
    )


def run(
    controllers: str | list[str] = DEFAULT_CONTROLLERS,
    suite: str = "standard",
    quick: bool = False,
    max_steps: int | None = None,
    jobs: int = 2,
    out: str = "out/benchmark",
    progress: bool = True,
    vehicle: str | None = None,
    payload: float | None = None,
) -> dict:
    """Run the benchmark; returns the summary rows and the paths written."""
    from truckgym.agents.controllers import make_controller

    specs = (
        [s.strip() for s in controllers.split(",")]
        if isinstance(controllers, str)
        else [str(s).strip() for s in controllers]
    )
    specs = [s for s in specs if s]
    if not specs:
        raise ValueError("controllers must name at least one controller")
    if len(set(specs)) != len(specs):
        raise ValueError(f"controllers must not repeat, got {specs}")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    if max_steps is not None and (
        isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1
    ):
        raise ValueError(f"max_steps must be an integer >= 1, got {max_steps!r}")
    if vehicle is not None or payload is not None:  # fail early on a bad vehicle or payload
        cfg = VehicleConfig.coerce(DEFAULT_VEHICLE if vehicle is None else vehicle, payload)
        payload = None if payload is None else cfg.payload
    for s in specs:  # fail early, here, on unknown controllers or missing model files
        make_controller(s)
    scenarios = load_suite("quick" if quick else suite)
    if max_steps is not None:
        scenarios = [
            Scenario(s.index, s.env, {**s.kwargs, "max_episode_steps": max_steps}, s.seed)
            for s in scenarios
        ]
    if vehicle is not None or payload is not None:
        scenarios = [with_vehicle(s, vehicle, payload) for s in scenarios]
    # every scenario's vehicle at the payload it will drive, checked here rather than in a worker
    checked = set()
    for s in scenarios:
        v, f = s.kwargs.get("vehicle", DEFAULT_VEHICLE), s.kwargs.get("payload")
        if repr((v, f)) not in checked:
            checked.add(repr((v, f)))
            VehicleConfig.coerce(v, f)
    work = [(c, s) for s in scenarios for c in specs]
    log.info(
        "%d controllers x %d scenarios = %d episodes on %d process(es)",
        len(specs),
        len(scenarios),
        len(work),
        jobs,
    )
    t0 = time.perf_counter()
    rows: list[dict] = []
    bar = tqdm(total=len(work), desc="episodes", disable=None if progress else True)
    try:
        if jobs == 1:
            try:
                for w in work:
                    rows.append(run_episode(*w))
                    bar.update()
            finally:
                _close_envs()
        else:
            ctx = mp.get_context("forkserver")
            with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
                futures = [pool.submit(_job, w) for w in work]
                for fut in as_completed(futures):
                    rows.append(fut.result())
                    bar.update()
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    rows.sort(key=lambda r: (specs.index(r["controller"]), r["scenario"]))
    summary = summarise(rows, specs)
    out_dir = Path(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    _write_csv(out_dir / "episodes.csv", rows)
    _write_csv(out_dir / "summary.csv", [format_row(r) for r in summary])
    table = markdown_table(summary)
    name = "quick" if quick else suite
    (out_dir / "summary.md").write_text(
        f"# Benchmark: suite `{name}`, {len(scenarios)} scenarios\n\n{table}\n"
        f"Vehicles: {_vehicles(rows)}.\n"
        f"Mean over the suite's episodes; travel time over completed episodes; max LTR and max "
        f"brake temperature are the worst episode's. {len(work)} episodes in {wall:.0f} s on "
        f"{jobs} process(es).\n"
    )
    png = plot(rows, specs, out_dir / "benchmark.png")
    log.info("benchmark (%d episodes, %.0f s):\n%s", len(work), wall, table)
    return {
        "summary": summary,
        "rows": rows,
        "table": table,
        "wall_s": wall,
        "paths": {
            "episodes": out_dir / "episodes.csv",
            "summary_csv": out_dir / "summary.csv",
            "summary_md": out_dir / "summary.md",
            "plot": png,
        },
    }


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
