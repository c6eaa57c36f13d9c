"""Time the ride-comfort and safety metrics: filter design, one streaming update per physics
step (per-sample and chunk paths, against scipy's sosfilt-with-state), batch evaluation and
the safety accumulator."""

from __future__ import annotations

import argparse
import logging
import time
from collections.abc import Callable

import numpy as np
from scipy import signal as _signal

from truckgym.envs.metrics import iso2631, safety, weighting
from truckgym.envs.vehicle.params import G

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--fs", type=float, default=240.0, help="sample rate [Hz] (default 240)")
    parser.add_argument(
        "--seconds", type=float, default=20.0, help="simulated record length [s] (default 20)"
    )
    parser.add_argument("--repeat", type=int, default=5, help="best of N repetitions (default 5)")
    parser.add_argument("--seed", type=int, default=0, help="random seed of the test signal")


def _best(fn: Callable[[], object], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run(fs: float = 240.0, seconds: float = 20.0, repeat: int = 5, seed: int = 0) -> dict:
    """Benchmark figures in microseconds (``*_us``: per call; ``*_us_per_sample``: per sample)."""
    fs = iso2631.design_filter("Wk", fs).fs  # validates fs
    n = max(round(seconds * fs), 1)
    repeat = max(int(repeat), 1)
    rng = np.random.default_rng(seed)
    acc = rng.normal(0.0, 0.5, size=(3, n))  # [m/s^2] seat accelerations
    acc[2] += G  # [m/s^2] a seat signal includes gravity
    rows = acc.T.tolist()
    out: dict[str, float] = {"fs": fs, "samples": float(n)}

    # Uncached design, as a new sample rate costs it once.
    out["design_wk_us"] = 1e6 * _best(lambda: weighting._design.__wrapped__("Wk", fs, True), repeat)

    meter = iso2631.ComfortMeter(fs)

    def per_sample() -> None:
        meter.reset()
        update = meter.update
        for ax, ay, az in rows:
            update(ax, ay, az)

    out["comfort_update_us"] = 1e6 * _best(per_sample, repeat) / n

    filters = tuple(iso2631.WeightingFilter(w, fs) for w in iso2631.SEAT_WEIGHTINGS)

    def filters_only() -> None:
        fx, fy, fz = filters
        for f in filters:
            f.reset()
        for ax, ay, az in rows:
            fx.step(ax)
            fy.step(ay)
            fz.step(az)

    out["filter_step_3axis_us"] = 1e6 * _best(filters_only, repeat) / n

    # The alternative the integrator asked to compare: sosfilt with carried zi, one sample.
    m = min(n, 2000)
    soss = [iso2631.design_filter(w, fs).sos.copy() for w in iso2631.SEAT_WEIGHTINGS]

    def sosfilt_per_sample() -> None:
        zis = [np.zeros((s.shape[0], 2)) for s in soss]
        for k in range(m):
            for i, s in enumerate(soss):
                _, zis[i] = _signal.sosfilt(s, acc[i, k : k + 1], zi=zis[i])

    out["sosfilt_zi_3axis_us"] = 1e6 * _best(sosfilt_per_sample, repeat) / m

    chunk = max(round(fs), 1)  # 1 s chunks

    def chunked() -> None:
        meter.reset()
        for k in range(0, n, chunk):
            meter.update_chunk(acc[0, k : k + chunk], acc[1, k : k + chunk], acc[2, k : k + chunk])

    out["comfort_chunk_us_per_sample"] = 1e6 * _best(chunked, repeat) / n
    out["evaluate_us_per_sample"] = (
        1e6 * _best(lambda: iso2631.evaluate(acc[0], acc[1], acc[2], fs), repeat) / n
    )

    nw = len(safety.WHEELS)
    m = min(n, 2000)
    fz = rng.uniform(1e4, 5e4, size=(m, nw))
    frc = rng.normal(0.0, 1e3, size=(3, m, nw))
    kin = rng.normal(0.0, 0.05, size=(2, m, nw))
    body = rng.normal(0.0, 0.1, size=(5, m))
    brakes = rng.uniform(100.0, 300.0, size=(m, nw))
    steps = [
        {
            "fx": frc[0, k].tolist(),
            "fy": frc[1, k].tolist(),
            "fz": fz[k].tolist(),
            "mz": frc[2, k].tolist(),
            "slip": kin[0, k].tolist(),
            "slip_angle": kin[1, k].tolist(),
            "roll": float(body[0, k]),
            "sideslip": float(body[1, k]),
            "lateral_acceleration": float(body[2, k]),
            "yaw_rate": float(body[3, k]),
            "lateral_offset": float(body[4, k]),
            "brake_temperature": brakes[k].tolist(),
        }
        for k in range(m)
    ]
    sacc = safety.SafetyAccumulator(1.0 / fs)

    def safety_updates() -> None:
        sacc.reset()
        for s in steps:
            sacc.update(**s)

    out["safety_update_us"] = 1e6 * _best(safety_updates, repeat) / m

    for key, value in out.items():
        log.info("%-30s %12.3f", key, value)
    return out


if __name__ == "__main__":
    from truckgym.cli import module_main

    raise SystemExit(module_main(__name__))
