"""Benchmark controllers on a seeded scenario suite (``truckgym benchmark``).

``truckgym benchmark --controllers cruise:60,jtg,gsrs,ppo --suite standard --out DIR`` drives
every controller through every scenario of the suite (``assets/agents/suites.yaml``, or a YAML
file of the same shape; :mod:`truckgym.agents.suites`): the same env arguments and reset seed
for all, so they meet the same road, roughness profile and initial speed. Episodes run in
parallel over ``--jobs`` processes, with a progress bar. Written to ``DIR``:

* ``episodes.csv`` - one row per (controller, run, scenario): return, end reason, travel time,
  mean speed, seat a_w (z) and a_v, max axle LTR, max sideslip, max brake temperature, ...;
  then the run (seed) of a learnt controller, whether the hottest drum passed the 260 C limit,
  the emergency stop's overrun and margin [m], the oracle's speed;
* ``summary.csv`` and ``summary.md`` - one row per controller, the same numbers formatted the
  same way: completion rate, mean return, mean speed, travel time (completed episodes), cab
  a_w and a_v, max LTR, max brake temperature, failures by reason and time-limit truncations;
  then the runs, the IQM of the return over runs x scenarios with its 95 % stratified-bootstrap
  interval (:mod:`truckgym.agents.statistics`, rliable), the finished rate (the road's end or
  the emergency stop), brake-limit violations, brake failures, emergency stops and overruns,
  and the IQM's interval of the bootstrap over the runs alone (rliable's default);
* ``seeds.csv`` (and a table in ``summary.md``) - per run of a controller with several seeds;
* ``improvement.csv`` (and a table in ``summary.md``) - with a controller of several seeds: its
  probability of improvement P(X > Y) over every other controller, with its interval (rliable);
* ``oracle.csv`` - with ``oracle``: every cruise episode of its search (scenario, speed, return);
* ``episodes.jsonl`` - each episode as it ends (its key: controller, model files, env
  arguments, seed, version); ``--resume`` takes the logged episodes from it and drives the rest,
  so a benchmark of hours can be stopped and continued (:mod:`truckgym.agents.episode_log`);
* ``benchmark.png`` - return, speed and brake temperature against the slope, a_v by class.

``--vehicle`` (a preset or a vehicle TOML) and ``--payload`` (fraction of the rated payload)
override every scenario's own vehicle and payload (a given vehicle replaces a scenario's
``vehicle_choices``, a given payload its ``payload_range``); by default each scenario drives its
own (the envs' default vehicle unless the suite names one). ``--groups``, ``--scenario-ids``
and ``--scenarios N`` drive a subset (:func:`~truckgym.agents.suites.select`); a scenario keeps
its seed, so it is the same episode as in the whole suite.

Controllers are specs (:func:`truckgym.agents.controllers.make_controller`): ``cruise:60``,
``cruise_pedal:60``, ``jtg``, ``cruise_jtg``, ``gsrs``, ``model``, ``ppo`` (the shipped
reference policy), ``sb3:<model.zip>``, or any ``package.module:Class[:args]``; and ``oracle``
(:mod:`truckgym.agents.oracle`), the best constant speed per scenario found by search. A learnt
controller with several seeds is one spec whose model path is a glob or a ``+``-separated list
(``sb3:runs/ppo_s*/model.zip``, ``sb3:a.zip+b.zip+c.zip``; a directory stands for its
``model.zip``): each model is a run, driven on every scenario, and its IQM spans seeds x
scenarios.
"""

from __future__ import annotations

import argparse
import functools
import glob
import logging
import math
import multiprocessing as mp
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from tqdm import tqdm

from truckgym.agents import oracle as orc
from truckgym.agents.benchmark_report import (
    COLUMNS,
    IMPROVEMENT_COLUMNS,
    SEED_COLUMNS,
    format_row,
    improvement_table,
    markdown_table,
    plot,
    seed_table,
    summarise,
    vehicles,
    write_csv,
)
from truckgym.agents.episode_log import EPISODE_LOG, EpisodeLog, episode_key  # re-exported
from truckgym.agents.policy import LEARNT, REFERENCES, reference_seed_paths
from truckgym.agents.statistics import DEFAULT_REPS, DEFAULT_SEED
from truckgym.agents.suites import SUITES_ASSET, Scenario, load_suite, select, with_vehicle
from truckgym.envs.vehicle.config import DEFAULT_VEHICLE, VehicleConfig

log = logging.getLogger(__name__)
DEFAULT_CONTROLLERS = "cruise:60,jtg,gsrs,ppo"


@functools.cache
def _brake_limit() -> float:
    """[C] the hottest-drum limit of a brake-limit violation (``metrics/safety.toml``)."""
    from truckgym.envs.metrics.safety import safety_params

    return float(safety_params().brake_temperature_limit)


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
    stop = info.get("emergency_stop")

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
        # appended: the run of a learnt controller, the long-descent safety outcomes
        "run": 0,
        "run_spec": spec,
        # of the drive down's hottest drum (the stop heats its drums by design, and the slope
        # table's brake criterion leaves the stop's step out too)
        "brake_limit_exceeded": int(float(m["max_brake_temperature_drive"]) > _brake_limit()),
        "emergency_stop": int(stop is not None),
        "stop_overrun_m": float("nan") if stop is None else float(stop["overrun"]),
        "stop_margin_m": float("nan") if stop is None else float(stop["margin"]),
        "oracle_speed_kmh": float("nan"),
        "max_brake_temperature_drive": float(m["max_brake_temperature_drive"]),  # [C]
    }


def _job(args: tuple[str, Scenario]) -> dict:
    return run_episode(*args)


# ------------------------------------------------------------------------------ controllers
def expand_runs(spec: str) -> list[str]:
    """The run specs of ``spec``: itself, or one per model of a learnt controller whose path is
    a glob or a ``+``-separated list (a directory: its ``model.zip``). ``ValueError`` if a glob
    matches nothing."""
    head, sep, rest = spec.partition(":")
    if head in REFERENCES and head != "ppo" and rest == "seeds":  # a shipped reference's seeds
        return [f"sb3:{p}" for p in reference_seed_paths(head)]
    if head not in LEARNT or not sep:
        return [spec]
    path, sep, args = rest.partition(":")
    if not any(c in path for c in "*?[+"):
        return [spec]
    paths = []
    for part in path.split("+"):
        found = sorted(glob.glob(part)) if any(c in part for c in "*?[") else [part]
        if not found:
            raise ValueError(f"controller {spec!r}: {part!r} matches no model")
        paths += found
    paths = [str(Path(p) / "model.zip") if Path(p).is_dir() else p for p in paths]
    return [f"{head}:{p}{sep}{args}" for p in paths]


def _specs(controllers) -> list[str]:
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
    return specs


def _check(jobs, max_steps) -> None:
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be an integer >= 1, got {jobs!r}")
    if max_steps is not None and (
        isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1
    ):
        raise ValueError(f"max_steps must be an integer >= 1, got {max_steps!r}")


def _scenarios(suite, quick, max_steps, vehicle, payload, subset) -> list[Scenario]:
    """The suite's scenarios to drive: the subset, the step cap and the vehicle override, each
    vehicle checked here rather than in a worker."""
    scenarios = select(load_suite("quick" if quick else suite), **subset)
    if max_steps is not None:
        scenarios = [s.with_kwargs(max_episode_steps=max_steps) for s in scenarios]
    if vehicle is not None or payload is not None:
        scenarios = [with_vehicle(s, vehicle, payload) for s in scenarios]
    checked = set()
    for s in scenarios:
        v, f = s.kwargs.get("vehicle", DEFAULT_VEHICLE), s.kwargs.get("payload")
        if repr((v, f)) not in checked:
            checked.add(repr((v, f)))
            VehicleConfig.coerce(v, f)
    return scenarios


# ------------------------------------------------------------------------------ the runs
class _Runner:
    """Drives (spec, scenario) episodes in rounds, in process or over a worker pool, each
    (spec, scenario index) once. With ``log``, each finished episode is appended to that JSON
    lines file at once (``EPISODE_LOG``), and with ``resume`` the episodes already in it are
    taken from it rather than driven again: a long benchmark that is stopped loses only the
    episodes in flight. The episodes are deterministic (the same code, seed and actions give
    the same trajectory), so a logged row is the row that driving again would give."""

    def __init__(self, jobs: int, progress: bool, log: Path | None = None, resume: bool = False):
        self.jobs, self.done, self.reused = jobs, {}, 0
        self.log = None if log is None else EpisodeLog(log, resume)
        self.bar = tqdm(total=0, desc="episodes", disable=None if progress else True)
        self.pool = None
        if jobs > 1:
            ctx = mp.get_context("forkserver")
            self.pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx)

    def _finish(self, c: str, s: Scenario, key: str, row: dict) -> None:
        self.done[(c, s.index)] = row
        if self.log is not None:
            self.log.append(key, row)
        self.bar.update()

    def drive(self, work: list[tuple[str, Scenario]]) -> None:
        work = list(
            {(c, s.index): (c, s) for c, s in work if (c, s.index) not in self.done}.values()
        )
        keys = {(c, s.index): episode_key(c, s) for c, s in work} if self.log is not None else {}
        todo = []
        for c, s in work:
            row = None if self.log is None else self.log.rows.get(keys[(c, s.index)])
            if row is None:
                todo.append((c, s))
            else:  # logged by the run that is resumed, under the same key
                self.done[(c, s.index)] = {**row, "controller": c, "scenario": s.index}
                self.reused += 1
        self.bar.total += len(todo)
        self.bar.refresh()
        if self.pool is None:
            for c, s in todo:
                self._finish(c, s, keys.get((c, s.index)), run_episode(c, s))
            return
        futures = {self.pool.submit(_job, w): w for w in todo}
        for fut in as_completed(futures):
            c, s = futures[fut]
            self._finish(c, s, keys.get((c, s.index)), fut.result())

    def close(self) -> None:
        self.bar.close()
        if self.log is not None:
            self.log.close()
        if self.pool is None:
            _close_envs()
        else:
            self.pool.shutdown()


def _drive_all(specs, runs, searches, scenarios, runner) -> tuple[list[dict], list[dict]]:
    """Every controller's rows (runs relabelled) and the oracle searches' episodes."""
    # scenario by scenario, as the env cache of a process wants (one road built per scenario)
    first = []
    for s in scenarios:
        first += [(r, s) for spec in specs if spec not in searches for r in runs[spec]]
        first += [(q.spec(v), s) for q in searches.values() for v in q.grid()]
    runner.drive(first)
    rows, tried = [], []
    for spec in specs:
        if spec in searches:
            r, t = orc.oracle_rows(spec, searches[spec], scenarios, runner)
            rows += r
            tried += t
            continue
        for k, run in enumerate(runs[spec]):
            for s in scenarios:
                row = dict(runner.done[(run, s.index)])
                rows.append({**row, "controller": spec, "run": k, "run_spec": run})
    return rows, tried


def _write(out_dir, name, scenarios, rows, tables, tried, run_info, specs) -> dict:
    summary, seeds, better = tables
    wall, jobs, driven, reused = run_info
    out_dir.mkdir(parents=True, exist_ok=True)
    write_csv(out_dir / "episodes.csv", rows)
    write_csv(out_dir / "summary.csv", [format_row(r) for r in summary])
    paths = {"episodes": out_dir / "episodes.csv", "summary_csv": out_dir / "summary.csv"}
    table = markdown_table(summary)
    seeds_md = ""
    if seeds:
        write_csv(out_dir / "seeds.csv", [format_row(r, SEED_COLUMNS) for r in seeds])
        paths["seeds"] = out_dir / "seeds.csv"
        seeds_md = f"\n## Per seed\n\n{markdown_table(seeds, SEED_COLUMNS)}"
    if better:
        write_csv(out_dir / "improvement.csv", [format_row(r, IMPROVEMENT_COLUMNS) for r in better])
        paths["improvement"] = out_dir / "improvement.csv"
        seeds_md += (
            "\n## Probability of improvement\n\n"
            f"{markdown_table(better, IMPROVEMENT_COLUMNS)}\n"
            "P(X > Y): the probability that a run of X scores a higher return than a run of Y on "
            "a scenario, averaged over the scenarios both drove (ties half; rliable), with the "
            "95 % interval of the bootstrap over each controller's runs within each scenario. "
            "Scenarios X better / worse: X's mean return over its runs above / below Y's.\n"
        )
    if tried:
        write_csv(out_dir / "oracle.csv", tried)
        paths["oracle"] = out_dir / "oracle.csv"
    (out_dir / "summary.md").write_text(
        f"# Benchmark: suite `{name}`, {len(scenarios)} scenarios\n\n{table}\n"
        f"Vehicles: {vehicles(rows)}.\n"
        f"Mean over the suite's episodes; travel time over completed episodes; max LTR and max "
        f"brake temperature are the worst episode's. {driven} episodes in {wall:.0f} s on "
        f"{jobs} process(es)" + (f", {reused} taken from the resumed log" if reused else "") + ".\n"
        "IQM: interquartile mean of the return over runs x scenarios, 95 % stratified-bootstrap "
        "interval over scenarios and runs (rliable); the interval over runs resamples only the "
        "runs within each scenario (rliable's default; exact for a single run). Finished: the "
        "road's end or the "
        f"emergency stop. Brake T over limit: hottest drum above {_brake_limit():g} C.\n" + seeds_md
    )
    paths["summary_md"] = out_dir / "summary.md"
    paths["plot"] = plot(rows, specs, out_dir / "benchmark.png")
    return {"table": table, "paths": paths}


# ------------------------------------------------------------------------------ CLI
def add_arguments(parser: argparse.ArgumentParser) -> None:
    from truckgym.eval.arguments import add_vehicle_arguments  # shared with eval's commands

    parser.add_argument(
        "--controllers",
        default=DEFAULT_CONTROLLERS,
        help="comma-separated controller specs (cruise:60, cruise_pedal:60, jtg, cruise_jtg, "
        "gsrs, model, oracle[:step=20:refine=1:gear=low], ppo, sb3:<zip>, sb3:<glob or a+b+c> for "
        "several seeds, module:Class[:args])",
    )
    parser.add_argument(
        "--suite",
        default="standard",
        help="suite name in assets/agents/suites.yaml (long_downgrade = long_downgrade_heldout) "
        "or a YAML file",
    )
    parser.add_argument("--quick", action="store_true", help="the two-scenario 'quick' suite")
    parser.add_argument(
        "--groups", default=None, help="only these groups of the suite (0-based: '0,2')"
    )
    parser.add_argument(
        "--scenario-ids", default=None, help="only these scenarios of the suite ('0,5,10-12')"
    )
    parser.add_argument(
        "--scenarios",
        type=int,
        default=None,
        help="only N scenarios, spread evenly over the (selected) suite",
    )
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
    parser.add_argument(
        "--reps", type=int, default=DEFAULT_REPS, help="bootstrap samples of the IQM interval"
    )
    parser.add_argument(
        "--bootstrap-seed", type=int, default=DEFAULT_SEED, help="seed of the bootstrap"
    )
    parser.add_argument("--out", default="out/benchmark", help="output directory")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="take the episodes already in OUT/episodes.jsonl (same controller, model files, "
        "env arguments, seed) from it instead of driving them again",
    )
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
    *,
    groups=None,
    scenario_ids=None,
    scenarios: int | None = None,
    reps: int = DEFAULT_REPS,
    bootstrap_seed: int = DEFAULT_SEED,
    resume: bool = False,
) -> dict:
    """Run the benchmark; returns the summary rows, the per-seed rows and the paths written.
    Every finished episode goes to ``out/episodes.jsonl`` as it ends; with ``resume`` the
    episodes already there (the same controller and model files, env arguments, seed and package
    version) are taken from it, so a stopped benchmark continues where it was."""
    from truckgym.agents.controllers import make_controller

    specs = _specs(controllers)
    _check(jobs, max_steps)
    if vehicle is not None or payload is not None:  # fail early on a bad vehicle or payload
        cfg = VehicleConfig.coerce(DEFAULT_VEHICLE if vehicle is None else vehicle, payload)
        payload = None if payload is None else cfg.payload
    searches = {s: q for s in specs if (q := orc.parse(s)) is not None}
    runs = {s: expand_runs(s) for s in specs if s not in searches}
    for rs in runs.values():  # fail early, here, on unknown controllers or missing model files
        for r in rs:
            make_controller(r)
    subset = {"groups": groups, "ids": scenario_ids, "count": scenarios}
    chosen = _scenarios(suite, quick, max_steps, vehicle, payload, subset)
    n_work = sum(len(r) for r in runs.values()) * len(chosen)
    n_work += sum(q.episodes() for q in searches.values()) * len(chosen)
    log.info(
        "%d controllers x %d scenarios: at most %d episodes on %d process(es)",
        len(specs),
        len(chosen),
        n_work,
        jobs,
    )
    t0 = time.perf_counter()
    runner = _Runner(jobs, progress, log=Path(out) / EPISODE_LOG, resume=resume)
    try:
        rows, tried = _drive_all(specs, runs, searches, chosen, runner)
    finally:
        runner.close()
    wall = time.perf_counter() - t0
    rows.sort(key=lambda r: (specs.index(r["controller"]), r["run"], r["scenario"]))
    stats = {"reps": reps, "bootstrap_seed": bootstrap_seed}
    summary = summarise(rows, specs, **stats)
    seeds = seed_table(rows, specs, **stats)
    better = improvement_table(rows, specs, **stats)
    name = "quick" if quick else suite
    run_info = (wall, jobs, len(runner.done) - runner.reused, runner.reused)
    res = _write(Path(out), name, chosen, rows, (summary, seeds, better), tried, run_info, specs)
    log.info(
        "benchmark (%d episodes, %d of them from the log, %.0f s):\n%s",
        len(runner.done),
        runner.reused,
        wall,
        res["table"],
    )
    return {
        "summary": summary,
        "seeds": seeds,
        "improvement": better,
        "rows": rows,
        "oracle": tried,
        "table": res["table"],
        "wall_s": wall,
        "paths": res["paths"],
    }


__all__ = [
    "COLUMNS",
    "DEFAULT_CONTROLLERS",
    "EPISODE_LOG",
    "SEED_COLUMNS",
    "SUITES_ASSET",
    "Scenario",
    "add_arguments",
    "episode_key",
    "expand_runs",
    "format_row",
    "load_suite",
    "markdown_table",
    "plot",
    "run",
    "run_episode",
    "summarise",
    "with_vehicle",
]


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
