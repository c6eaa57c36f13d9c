"""ISO 8608 profiles: PSD level and slope (Welch), rms vs PSD integral, two-track coherence."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import csd, welch

from truckgym.envs.roads.roughness import (
    CLASSES,
    band,
    coherence,
    iso8608_profile,
    psd_integral,
    roughness_class,
    spectrum_constants,
)

DX = 0.1  # [m]
LENGTH = 2000.0  # [m]
NPERSEG = 4096  # 410 m Welch segments: 0.0024 1/m resolution, ~9 segments per profile


def _welch_mean(road_class: str, seeds: range, track_width=None):
    """Welch PSDs (and the cross-spectrum for two tracks) averaged over seeds."""
    acc = None
    for seed in seeds:
        z = iso8608_profile(
            road_class, LENGTH, DX, np.random.default_rng(seed), track_width=track_width
        )
        if track_width is None:
            n, g = welch(z, fs=1 / DX, nperseg=NPERSEG)
            parts = (g,)
        else:
            n, gl = welch(z[0], fs=1 / DX, nperseg=NPERSEG)
            _, gr = welch(z[1], fs=1 / DX, nperseg=NPERSEG)
            _, glr = csd(z[0], z[1], fs=1 / DX, nperseg=NPERSEG)
            parts = (gl, gr, glr)
        acc = parts if acc is None else tuple(a + b for a, b in zip(acc, parts, strict=True))
    return n, tuple(a / len(seeds) for a in acc)


def _fit(n, g):
    """Least-squares line through log G vs log(n/n0) inside [0.05, 2] 1/m (away from the band
    edges, where the Welch window leaks): returns (Gd(n0), slope)."""
    n0 = spectrum_constants()["n0"]
    sel = (n >= 0.05) & (n <= 2.0)
    slope, icpt = np.polyfit(np.log(n[sel] / n0), np.log(g[sel]), 1)
    return float(np.exp(icpt)), float(slope)


def _check_class(road_class: str, seeds: range) -> None:
    n, (g,) = _welch_mean(road_class, seeds)
    g0, slope = _fit(n, g)
    c = roughness_class(road_class)
    # with ~9 x len(seeds) averaged segments and ~800 bins in the fit, the level is known to
    # about 1 % and the slope to 0.01; 8 % / 0.05 leave margin for window leakage of n^-2
    assert slope == pytest.approx(-2.0, abs=0.05)
    assert g0 == pytest.approx(c.gd_n0, rel=0.08)
    assert c.lower <= g0 and (c.upper == 0.0 or g0 <= c.upper)


def test_psd_class_c_level_and_slope():
    _check_class("C", range(8))


@pytest.mark.slow
@pytest.mark.parametrize("road_class", CLASSES)
def test_psd_every_class_level_and_slope(road_class):
    _check_class(road_class, range(40))


def test_rms_matches_psd_integral_over_the_generated_band():
    _, n_lo, n_hi, _ = band(LENGTH, DX)
    spec = spectrum_constants()
    # the generated band's edges are half a line outside the first and last FFT line
    assert n_lo <= spec["n_min"] + 1e-3 and n_hi >= spec["n_max"] - 1e-3
    for road_class in ("A", "C", "E"):
        expected = psd_integral(road_class, n_lo, n_hi)  # [m^2]
        var = [
            np.var(iso8608_profile(road_class, LENGTH, DX, np.random.default_rng(s)))
            for s in range(20)
        ]
        # a full FFT period would match exactly; the profile is the period cut to 2000 m,
        # which leaves a few % scatter per realisation (the 0.011 1/m lines barely repeat)
        assert np.mean(var) == pytest.approx(expected, rel=0.03)
        assert np.sqrt(np.max(var)) / np.sqrt(expected) < 1.15
        assert np.sqrt(np.min(var)) / np.sqrt(expected) > 0.85
    # ISO band, class C: sqrt(256e-6 * 0.01 * (1/0.011 - 1/2.83)) = 15.23 mm
    assert np.sqrt(psd_integral("C", 0.011, 2.83)) == pytest.approx(0.015226, abs=1e-6)


def _check_coherence(road_class: str, seeds: range, tol: float) -> None:
    b = 1.84
    n, (gl, gr, glr) = _welch_mean(road_class, seeds, track_width=b)
    sel = (n >= 0.03) & (n <= 2.5)
    msc = np.abs(glr[sel]) ** 2 / (gl[sel] * gr[sel])
    model = coherence(road_class, n[sel], b) ** 2
    # both tracks carry the class PSD
    g0r, slope_r = _fit(n, gr)
    assert slope_r == pytest.approx(-2.0, abs=0.05)
    assert g0r == pytest.approx(roughness_class(road_class).gd_n0, rel=0.08)
    # the estimate of the magnitude-squared coherence has a bias ~ (1 - msc)^2 / K and a
    # scatter ~ sqrt(2 / K) (1 - msc) for K averaged segments; averaged over 20 neighbouring
    # bins its error stays below tol
    k = 20
    m = len(msc) // k * k
    err = msc[:m].reshape(-1, k).mean(1) - model[:m].reshape(-1, k).mean(1)
    assert np.max(np.abs(err)) < tol


def test_two_track_coherence_class_c():
    _check_coherence("C", range(10), 0.06)


@pytest.mark.slow
@pytest.mark.parametrize("road_class", ["A", "B", "D", "E", "F"])
def test_two_track_coherence_other_classes(road_class):
    _check_coherence(road_class, range(30), 0.04)


def test_coherence_model_limits():
    b = 1.84
    assert coherence("C", 1e-6, b) == pytest.approx(1.0, abs=1e-9)
    assert coherence("C", 10.0, b) < 0.01
    # class C at W = 1 rad/m: [1 + (1.84 / 3.0)^2]^-1.3
    assert coherence("C", 1 / (2 * np.pi), b) == pytest.approx((1 + (b / 3.0) ** 2) ** -1.3)
    assert np.all(coherence("G", [0.01, 1.0], b) == 0.0)


def test_shapes_determinism_and_independence():
    one = iso8608_profile("B", 100.0, 0.05, np.random.default_rng(3))
    assert one.shape == (2001,)
    two = iso8608_profile("B", 100.0, 0.05, np.random.default_rng(3), track_width=1.8)
    assert two.shape == (2, 2001)
    again = iso8608_profile("B", 100.0, 0.05, np.random.default_rng(3), track_width=1.8)
    assert np.array_equal(two, again)
    other = iso8608_profile("B", 100.0, 0.05, np.random.default_rng(4), track_width=1.8)
    assert not np.allclose(two, other)
    assert np.corrcoef(two[0], other[0])[0, 1] < 0.5


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"road_class": "Z"}, "road_class"),
        ({"length": -5.0}, "length"),
        ({"dx": 0.0}, "dx"),
        ({"track_width": -1.0}, "track_width"),
        ({"rng": 42}, "rng"),
    ],
)
def test_bad_arguments_raise(kwargs, match):
    args = {"road_class": "C", "length": 100.0, "dx": 0.1, "rng": np.random.default_rng(0)}
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        iso8608_profile(**args)
