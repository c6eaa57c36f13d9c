"""Aggregate statistics of a benchmark: the interquartile mean (IQM) of the episode returns with
a stratified-bootstrap confidence interval, computed with ``rliable`` (Agarwal et al., "Deep
RL at the edge of the statistical precipice", NeurIPS 2021).

**The score matrix.** rliable takes, per controller, a matrix of shape (runs x tasks). Here a
*task* is a scenario of the suite and a *run* is one seed of a learnt controller (one trained
model); a deterministic baseline has one run. :func:`score_matrix` builds it from the episode
rows (every run must have driven every scenario). The IQM (``rliable.metrics.aggregate_iqm``)
is the 25 % trimmed mean over all runs x tasks entries together.

**The interval.** rliable's stratified bootstrap resamples the runs within each task (the
strata); with ``task_bootstrap=True`` it first resamples the tasks too. A baseline with a single
run has nothing to resample within a task, so the runs-only bootstrap would give it a zero-width
interval; the benchmark therefore always bootstraps tasks and runs (``task_bootstrap=True``):
the interval answers "what IQM would another draw of scenarios (and, for a learnt controller,
of seeds) give", the same question for every controller, so the intervals compare. They are
percentile intervals (``confidence`` 0.95 by default) over ``reps`` bootstrap samples.

**Over runs only.** rliable's own default, and the interval of Agarwal et al.'s figures, is the
runs-only stratified bootstrap (``task_bootstrap=False``): the suite is fixed, and only the
seeds of a learnt controller vary. A deterministic baseline then has an exact IQM (a
zero-width interval), and a learnt controller's interval says how much its IQM depends on the
training seed. :func:`iqm_interval` gives it with ``task_bootstrap=False``; the benchmark
reports it beside the scenarios-and-runs interval.

**Probability of improvement.** Two controllers driven on the same scenarios are compared
scenario by scenario: P(X > Y) is the probability that a run of X scores higher than a run of
Y on a scenario, averaged over the scenarios (rliable's ``probability_of_improvement``, the
Mann-Whitney U statistic per task; ties count half). Its interval is rliable's stratified
independent bootstrap (the runs of each controller resampled within each scenario), as in
rliable's own examples. :func:`improvement_probability` computes it with a vectorised form of
the same statistic (equal to rliable's to rounding: ``tests/agents/test_statistics.py``),
because rliable's loops over the scenarios with SciPy's test in each bootstrap sample (about
40 s per pair at 10,000 samples on 78 scenarios).

**Determinism.** rliable's resampling draws from NumPy's global random state (its
``StratifiedBootstrap.update_indices`` calls ``np.random.choice``), not from the
``random_state`` it may be given (which ``arch`` deprecates): :func:`iqm_interval` seeds the
global state from ``seed`` and puts it back afterwards, so the same inputs give the same
interval bit for bit, and the caller's random stream is untouched.
"""

from __future__ import annotations

import contextlib
import math

import numpy as np

DEFAULT_REPS = 10_000  # bootstrap samples (rliable's own default is 50,000)
DEFAULT_SEED = 0  # of the bootstrap
CONFIDENCE = 0.95


@contextlib.contextmanager
def _global_seed(seed: int):
    # rliable resamples with the legacy global state: seeded here, put back afterwards
    state = np.random.get_state()  # noqa: NPY002
    np.random.seed(seed)  # noqa: NPY002
    try:
        yield
    finally:
        np.random.set_state(state)  # noqa: NPY002


def iqm(scores) -> float:
    """The interquartile mean of ``scores`` (any shape): rliable's ``aggregate_iqm``."""
    from rliable import metrics

    return float(metrics.aggregate_iqm(np.asarray(scores, dtype=float)))


def _matrix(scores, name: str = "scores") -> np.ndarray:
    m = np.asarray(scores, dtype=float)
    if m.ndim != 2 or m.size == 0:
        raise ValueError(f"{name} must be a non-empty (runs x tasks) matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise ValueError(f"{name} must be finite")
    return m


def _check_bootstrap(reps, confidence) -> None:
    if isinstance(reps, bool) or not isinstance(reps, int) or reps < 1:
        raise ValueError(f"reps must be an integer >= 1, got {reps!r}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")


def iqm_interval(
    scores,
    *,
    reps: int = DEFAULT_REPS,
    seed: int = DEFAULT_SEED,
    confidence: float = CONFIDENCE,
    task_bootstrap: bool = True,
) -> tuple[float, float, float]:
    """(IQM, lower, upper) of the (runs x tasks) ``scores``: the point estimate and the
    ``confidence`` stratified-bootstrap interval over tasks and runs, or over the runs within
    each task only with ``task_bootstrap=False`` (module notes)."""
    from rliable import library, metrics

    m = _matrix(scores)
    _check_bootstrap(reps, confidence)
    if not task_bootstrap and m.shape[0] == 1:  # nothing to resample: the IQM is exact
        point = iqm(m)
        return point, point, point
    with _global_seed(seed):
        point, interval = library.get_interval_estimates(
            {"c": m},
            metrics.aggregate_iqm,
            task_bootstrap=task_bootstrap,
            reps=reps,
            confidence_interval_size=confidence,
        )
    lo, hi = (float(x) for x in np.asarray(interval["c"]).ravel())
    return float(point["c"]), lo, hi


def improvement(scores_x, scores_y) -> float:
    """P(X > Y): per task, the share of (run of X, run of Y) pairs in which X scores higher,
    ties counting half (the Mann-Whitney U statistic over the pairs), averaged over the tasks;
    rliable's ``metrics.probability_of_improvement``, vectorised."""
    x, y = np.asarray(scores_x, dtype=float), np.asarray(scores_y, dtype=float)
    gt = (x[:, None, :] > y[None, :, :]).mean(axis=(0, 1))
    eq = (x[:, None, :] == y[None, :, :]).mean(axis=(0, 1))
    return float(np.mean(gt + 0.5 * eq))


def improvement_probability(
    scores_x,
    scores_y,
    *,
    reps: int = DEFAULT_REPS,
    seed: int = DEFAULT_SEED,
    confidence: float = CONFIDENCE,
) -> tuple[float, float, float]:
    """(P(X > Y), lower, upper) of two (runs x tasks) score matrices over the same tasks (in the
    same order): the probability of improvement and its ``confidence`` interval from rliable's
    stratified independent bootstrap (each controller's runs resampled within each task)."""
    from rliable import library

    x, y = _matrix(scores_x, "scores_x"), _matrix(scores_y, "scores_y")
    if x.shape[1] != y.shape[1]:
        raise ValueError(
            f"scores_x and scores_y must have the same tasks, got {x.shape[1]} and {y.shape[1]}"
        )
    _check_bootstrap(reps, confidence)
    if x.shape[0] == 1 and y.shape[0] == 1:  # nothing to resample
        p = improvement(x, y)
        return p, p, p
    with _global_seed(seed):
        point, interval = library.get_interval_estimates(
            {"c": (x, y)},
            improvement,
            reps=reps,
            confidence_interval_size=confidence,
        )
    lo, hi = (float(v) for v in np.asarray(interval["c"]).ravel())
    return float(point["c"]), lo, hi


def score_matrix(rows: list[dict], key: str = "return") -> np.ndarray:
    """The (runs x tasks) matrix of ``key`` over the episode ``rows`` of one controller: one row
    per run (``row["run"]``, sorted), one column per scenario (``row["scenario"]``, sorted).
    ``ValueError`` if a run misses a scenario."""
    runs = sorted({r.get("run", 0) for r in rows})
    tasks = sorted({r["scenario"] for r in rows})
    at = {(r.get("run", 0), r["scenario"]): float(r[key]) for r in rows}
    missing = [(u, t) for u in runs for t in tasks if (u, t) not in at]
    if missing:
        raise ValueError(f"every run must drive every scenario: missing (run, scenario) {missing}")
    return np.array([[at[(u, t)] for t in tasks] for u in runs], dtype=float)


def descent_counts(rows: list[dict]) -> dict:
    """The long-descent safety counts over episode ``rows``: brake-limit violations (hottest
    drum above the limit), brake failures, emergency stops run and overrun, the largest
    overrun [m] (0 without a stop) and the rate [%] of episodes that finished (the road's end or
    the emergency stop, no failure, no time limit). A stop that a failure ended (a rollover or
    lane departure while braking: its episode's ``end``) is that failure, counted with the
    failures, not an overrun: its stopping distance is undefined (``inf`` in the row)."""
    stops = [r for r in rows if r["emergency_stop"]]
    overruns = [float(r["stop_overrun_m"]) for r in stops if r["end"] == "emergency_stop"]
    finished = sum(r["end"] in ("end", "emergency_stop") for r in rows)
    return {
        "finished_rate": 100.0 * finished / len(rows) if rows else math.nan,
        "brake_limit_violations": sum(int(r["brake_limit_exceeded"]) for r in rows),
        "brake_failures": sum(r["end"] == "brake_failure" for r in rows),
        "emergency_stops": len(stops),
        "stop_overruns": sum(x > 0.0 for x in overruns),
        "max_stop_overrun_m": max(overruns, default=0.0),
    }


__all__ = [
    "CONFIDENCE",
    "DEFAULT_REPS",
    "DEFAULT_SEED",
    "descent_counts",
    "improvement",
    "improvement_probability",
    "iqm",
    "iqm_interval",
    "score_matrix",
]
