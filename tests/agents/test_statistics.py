"""The benchmark's statistics: the IQM and its stratified-bootstrap interval (rliable), the score
matrix of runs x scenarios and the long-descent counts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from truckgym.agents.statistics import (
    descent_counts,
    improvement,
    improvement_probability,
    iqm,
    iqm_interval,
    score_matrix,
)

#: 2 runs x 4 scenarios of known returns: the 25 % trimmed mean of 1..8 drops 1, 2 and 7, 8
SCORES = np.array([[8.0, 1.0, 5.0, 3.0], [2.0, 7.0, 4.0, 6.0]])
IQM = (3.0 + 4.0 + 5.0 + 6.0) / 4.0


def test_the_iqm_of_known_numbers_is_exact():
    assert iqm(SCORES) == IQM
    assert iqm(np.arange(1.0, 13.0)) == np.mean(np.arange(4.0, 10.0))  # 12 values: drop 3 + 3
    point, lo, hi = iqm_interval(SCORES, reps=500)
    assert point == IQM
    assert lo < IQM < hi
    assert lo >= 1.0 and hi <= 8.0


def test_the_interval_is_deterministic_and_leaves_the_global_state_alone():
    # rliable draws from the legacy global state: it must come back as it was
    np.random.seed(123)  # noqa: NPY002
    before = np.random.random()  # noqa: NPY002
    np.random.seed(123)  # noqa: NPY002
    a = iqm_interval(SCORES, reps=300, seed=7)
    assert np.random.random() == before  # noqa: NPY002 - the caller's stream is untouched
    assert iqm_interval(SCORES, reps=300, seed=7) == a
    assert iqm_interval(SCORES, reps=300, seed=8) != a


def test_a_single_run_gets_an_interval_from_the_scenarios():
    one = np.array([[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]])
    point, lo, hi = iqm_interval(one, reps=400)
    assert point == 4.5 and lo < 4.5 < hi
    # all scenarios alike: nothing to resample, a zero-width interval at the value
    assert iqm_interval(np.full((1, 5), 2.5), reps=50) == (2.5, 2.5, 2.5)


def test_the_interval_over_runs_only():
    """rliable's default bootstrap resamples the runs within each scenario: a single run has an
    exact IQM; runs that agree on every scenario leave nothing to vary; otherwise the interval
    holds the IQM and is narrower here than the one that also resamples the scenarios (the
    scenarios differ far more than the runs)."""
    one = np.array([[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]])
    assert iqm_interval(one, reps=400, task_bootstrap=False) == (4.5, 4.5, 4.5)
    same = np.vstack([one, one, one])
    assert iqm_interval(same, reps=400, task_bootstrap=False) == (4.5, 4.5, 4.5)
    rng = np.random.default_rng(1)
    runs = 10.0 * np.arange(20.0) + rng.normal(size=(3, 20))  # 3 runs x 20 scenarios
    point, lo, hi = iqm_interval(runs, reps=1000, task_bootstrap=False)
    _, lo_t, hi_t = iqm_interval(runs, reps=1000)
    assert lo < point < hi
    assert hi - lo < 0.2 * (hi_t - lo_t)


def test_the_probability_of_improvement_is_rliables():
    """The vectorised statistic equals rliable's (SciPy's Mann-Whitney U per task) on random
    scores with ties, and its known values: 1 when X wins every pair, 0.5 against itself."""
    from rliable import metrics

    rng = np.random.default_rng(2)
    for nx, ny in ((3, 1), (2, 4), (1, 1)):
        x = np.round(rng.normal(size=(nx, 30)), 1)  # rounded: some ties
        y = np.round(rng.normal(size=(ny, 30)), 1)
        assert improvement(x, y) == pytest.approx(
            metrics.probability_of_improvement(x, y), abs=1e-12
        )
    x = rng.normal(size=(3, 10))
    assert improvement_probability(x + 100.0, x[:1], reps=200) == (1.0, 1.0, 1.0)
    assert improvement(x, x) == 0.5
    # two single runs: nothing to resample, the share of scenarios won
    a, b = np.array([[1.0, 2.0, 3.0, 4.0]]), np.array([[0.0, 3.0, 2.0, 4.0]])
    assert improvement_probability(a, b, reps=50) == (0.625, 0.625, 0.625)


def test_the_interval_of_the_improvement_holds_it_and_repeats():
    rng = np.random.default_rng(3)
    x = rng.normal(0.3, 1.0, size=(3, 40))
    y = rng.normal(0.0, 1.0, size=(1, 40))
    p, lo, hi = improvement_probability(x, y, reps=500, seed=4)
    assert 0.0 <= lo < p < hi <= 1.0
    assert improvement_probability(x, y, reps=500, seed=4) == (p, lo, hi)
    with pytest.raises(ValueError, match="the same tasks"):
        improvement_probability(x, y[:, :5])
    with pytest.raises(ValueError, match="scores_y must be finite"):
        improvement_probability(x, np.full((1, 40), np.nan))


def test_bad_scores_are_named():
    with pytest.raises(ValueError, match=r"\(runs x tasks\) matrix"):
        iqm_interval(np.arange(3.0))
    with pytest.raises(ValueError, match="finite"):
        iqm_interval(np.array([[1.0, np.nan]]))
    with pytest.raises(ValueError, match="reps must be an integer"):
        iqm_interval(SCORES, reps=0)


def _row(run, scenario, ret, **kw):
    base = {
        "run": run,
        "scenario": scenario,
        "return": ret,
        "end": "end",
        "emergency_stop": 0,
        "stop_overrun_m": float("nan"),
        "brake_limit_exceeded": 0,
    }
    return base | kw


def test_the_score_matrix_is_runs_by_scenarios():
    rows = [_row(u, t, 10 * u + t) for u in (1, 0) for t in (5, 2, 9)]
    m = score_matrix(rows)
    assert m.tolist() == [[2.0, 5.0, 9.0], [12.0, 15.0, 19.0]]
    with pytest.raises(ValueError, match="every run must drive every scenario"):
        score_matrix(rows[:-1])


def test_the_descent_counts():
    rows = [
        _row(0, 0, 1.0),
        _row(0, 1, 1.0, end="brake_failure", brake_limit_exceeded=1),
        _row(0, 2, 1.0, end="emergency_stop", emergency_stop=1, stop_overrun_m=0.0),
        _row(0, 3, 1.0, end="emergency_stop", emergency_stop=1, stop_overrun_m=12.5),
        _row(0, 4, 1.0, end="time_limit", brake_limit_exceeded=1),
        # a rollover while braking: the failure, not an infinite overrun
        _row(0, 5, 1.0, end="rollover", emergency_stop=1, stop_overrun_m=math.inf),
    ]
    c = descent_counts(rows)
    assert c == {
        "finished_rate": 50.0,
        "brake_limit_violations": 2,
        "brake_failures": 1,
        "emergency_stops": 3,
        "stop_overruns": 1,
        "max_stop_overrun_m": 12.5,
    }
