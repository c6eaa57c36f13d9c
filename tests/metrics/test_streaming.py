"""Streaming weighting and the online comfort meter equal the batch forms."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from truckgym.envs.metrics import iso2631

ATOL = 1e-9  # issue 4: streaming equals batch to 1e-9 (signals of order 1-10 m/s^2)


def _signal(rng, n, fs):
    t = np.arange(n) / fs
    # broadband road-like content plus gravity and a slow swell, so offset handling matters
    return 9.81 + 0.8 * np.sin(2 * np.pi * 1.3 * t) + rng.normal(0.0, 1.5, n)


def _random_split(rng, n, max_chunk):
    cuts, k = [], 0
    while k < n:
        step = int(rng.integers(0, max_chunk + 1))  # includes empty chunks
        cuts.append((k, min(n, k + step)))
        k += step
    return cuts


@pytest.mark.parametrize("fs", [100.0, 240.0, 1000.0])
@pytest.mark.parametrize("name", ["Wk", "Wd"])
def test_filter_step_and_chunks_equal_batch(name, fs):
    rng = np.random.default_rng(int(fs) + len(name))
    x = _signal(rng, int(20 * fs), fs)
    ref = iso2631.weighted(x, fs, name)
    f = iso2631.WeightingFilter(name, fs)
    per_sample = np.array([f.step(v) for v in x.tolist()])
    np.testing.assert_allclose(per_sample, ref, rtol=0, atol=ATOL)
    f.reset()
    pieces = []
    for i, (a, b) in enumerate(_random_split(rng, x.size, 700)):
        if i % 3 == 1:  # mix the two paths on the same state
            pieces.append(np.array([f.step(v) for v in x[a:b].tolist()]))
        else:
            pieces.append(f.process(x[a:b]))
    np.testing.assert_allclose(np.concatenate(pieces), ref, rtol=0, atol=ATOL)


def test_per_sample_path_is_bit_identical_to_sosfilt():
    # Same direct-form-II-transposed recursion in the same order: not only 1e-9 but exact
    # (documented in the report; a platform with fused multiply-add in scipy could differ in
    # the last bit, which the 1e-9 contract above still covers).
    rng = np.random.default_rng(1)
    fs = 240.0
    x = _signal(rng, 5000, fs)
    f = iso2631.WeightingFilter("Wk", fs)
    got = np.array([f.step(v) for v in x.tolist()])
    assert np.max(np.abs(got - iso2631.weighted(x, fs, "Wk"))) <= 1e-12


def _assert_results_close(a: iso2631.ComfortResult, b: iso2631.ComfortResult, rtol=1e-9):
    for fld in dataclasses.fields(a):
        va, vb = getattr(a, fld.name), getattr(b, fld.name)
        if isinstance(va, (str, int)):
            assert va == vb, fld.name
        else:
            np.testing.assert_allclose(va, vb, rtol=rtol, atol=1e-12, err_msg=fld.name)


def test_comfort_meter_equals_evaluate_for_any_chunking():
    fs = 240.0
    rng = np.random.default_rng(42)
    n = int(45 * fs)
    ax, ay, az = (_signal(rng, n, fs) - 9.81, 0.5 * _signal(rng, n, fs), _signal(rng, n, fs))
    ref = iso2631.evaluate(ax, ay, az, fs)
    ref_w = [
        iso2631.weighted(a, fs, w)
        for a, w in zip((ax, ay, az), iso2631.SEAT_WEIGHTINGS, strict=True)
    ]
    meter = iso2631.ComfortMeter(fs)
    got_w = []
    for i, (a, b) in enumerate(_random_split(rng, n, 900)):
        if i % 2:
            got_w += [meter.update(*s) for s in zip(ax[a:b], ay[a:b], az[a:b], strict=True)]
        else:
            got_w += list(meter.update_chunk(ax[a:b], ay[a:b], az[a:b]).T)
    np.testing.assert_allclose(np.array(got_w).T, np.array(ref_w), rtol=0, atol=ATOL)
    _assert_results_close(meter.result(), ref)
    assert meter.a_w == pytest.approx(ref.a_w, rel=1e-9)
    assert meter.a_v == pytest.approx(ref.a_v, rel=1e-9)
    assert meter.vdv == pytest.approx(ref.vdv, rel=1e-9)
    assert meter.mtvv == pytest.approx(ref.mtvv, rel=1e-9)


def test_running_values_are_the_values_of_the_record_so_far():
    fs = 200.0
    rng = np.random.default_rng(9)
    x = rng.normal(0.0, 1.0, size=(3, int(10 * fs)))
    meter = iso2631.ComfortMeter(fs, factors="health")
    for k in range(x.shape[1]):
        meter.update(*x[:, k])
        if k + 1 in (1, 150, 201, 1333):
            _assert_results_close(
                meter.result(), iso2631.evaluate(*x[:, : k + 1], fs, factors="health")
            )


def test_mtvv_window_drift_is_bounded_over_a_long_quiet_tail():
    # A big shock then a long quiet record: a running add/subtract sum would keep the shock's
    # rounding residue; the meter recomputes the window exactly once per window.
    fs = 100.0
    n = int(200 * fs)
    z = np.full(n, 1e-3)
    z[50] = 500.0
    meter = iso2631.ComfortMeter(fs)
    for v in z.tolist():
        meter.update(0.0, 0.0, v)
    w = iso2631.weighted(z, fs, "Wk")
    exact_window = math.fsum((w[-int(fs) :] ** 2).tolist())
    assert meter._wsum[2] == pytest.approx(exact_window, rel=1e-9)
    assert meter.mtvv[2] == pytest.approx(iso2631.mtvv(w, fs), rel=1e-12)


def test_meter_reset_empty_and_errors():
    meter = iso2631.ComfortMeter(240.0)
    assert meter.result().a_v == 0.0 and meter.n_samples == 0
    meter.update(0.1, 0.2, 9.81)
    meter.update_chunk([], [], [])
    assert meter.n_samples == 1
    meter.reset()
    assert meter.n_samples == 0 and meter.a_w == (0.0, 0.0, 0.0)
    for _ in range(500):
        meter.update(0.0, 0.0, 9.81)  # gravity only
    assert meter.a_v == 0.0 and meter.result().label == "not uncomfortable"
    with pytest.raises(ValueError, match="ay must be finite"):
        meter.update(0.0, float("nan"), 0.0)
    with pytest.raises(ValueError, match="ax, ay, az must be 1-D arrays of the same length"):
        meter.update_chunk([0.0, 1.0], [0.0], [0.0, 1.0])
    with pytest.raises(ValueError, match="az must be finite"):
        meter.update_chunk([0.0], [0.0], [np.inf])
    with pytest.raises(ValueError, match="fs must be in"):
        iso2631.ComfortMeter(0.0)
    with pytest.raises(ValueError, match="x must be 1-D"):
        iso2631.WeightingFilter("Wk", 240.0).process(np.zeros((2, 2)))


def test_the_running_total_value_spans_the_last_chunks():
    """The env's 1 s window: the total value of the r.m.s. over the last ``running_chunks``
    updates (whole chunks, divided by the samples they hold)."""
    fs = 240.0
    rng = np.random.default_rng(3)
    x = rng.normal(0.0, 1.0, (3, 24 * 25))
    meter = iso2631.ComfortMeter(fs, running_chunks=10)
    assert meter.a_v_running == 0.0
    w = np.concatenate(
        [meter.update_chunk(*x[:, k : k + 24]) for k in range(0, x.shape[1], 24)], axis=1
    )
    last = w[:, -240:]  # the last 10 chunks of 24 samples
    assert meter.a_v_running == pytest.approx(np.sqrt((last**2).sum() / 240), rel=1e-12)
    one = iso2631.ComfortMeter(fs, running_chunks=10)
    w1 = one.update_chunk(*x[:, :12])  # before the window fills: over the samples it holds
    assert one.a_v_running == pytest.approx(np.sqrt((w1**2).sum() / 12), rel=1e-12)
    meter.reset()
    assert meter.a_v_running == 0.0
    with pytest.raises(ValueError, match="a_v_running needs"):
        _ = iso2631.ComfortMeter(fs).a_v_running
    with pytest.raises(ValueError, match="running_chunks must be an integer"):
        iso2631.ComfortMeter(fs, running_chunks=0)
