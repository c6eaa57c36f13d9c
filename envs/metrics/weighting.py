"""ISO 2631-1:1997 frequency weightings (Annex A) and their digital realisation: the analog
responses, the digital filters, :func:`weighted` for a record and :class:`WeightingFilter` for
a stream (the evaluation of the weighted signal: :mod:`truckgym.envs.metrics.iso2631`).

Digital filter (docs/metrics.md). The bilinear transform cannot hold the 2 % tolerance up to
0.4 fs: it maps analog infinity to Nyquist, so the 1/f (Ht) and 1/f^2 (Hl) asymptotes are
compressed (-90 % at 0.4 fs, even with pre-warping). Instead the poles and the finite zeros are
mapped exactly, z = exp(s T) (matched z-transform), and the zeros at infinity are replaced by
a few minimum-phase zeros fitted by *linear* least squares to the analog power response
|H(j 2 pi f)|^2, including the 100 Hz band limit (a pole above Nyquist maps to a harmless pole
near the origin and its in-band roll-off is absorbed by the fit). The fit matches magnitude, not
phase: ISO 2631-1 evaluates r.m.s.-type quantities of the weighted signal.

Initial state: every filter is taken to be at rest at the record's first sample (the signal is
assumed to have had that value for ever), implemented by subtracting the first sample. All
weightings have a double zero at DC, so this is exactly the steady state for the first sample:
gravity and sensor offsets produce no start-up transient, and a constant signal gives
``a_w = 0`` exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cache, lru_cache

import numpy as np
from scipy import signal as _signal

from truckgym.envs.params import check_fields_finite, check_positive, from_asset, unit
from truckgym.envs.validation import finite_array, scalar_in_range

__all__ = [
    "AXES",
    "SEAT_WEIGHTINGS",
    "WEIGHTINGS",
    "DesignSettings",
    "DigitalWeighting",
    "WeightingFilter",
    "WeightingParams",
    "check_fs",
    "design_filter",
    "weighted",
    "weighting_magnitude",
    "weighting_params",
    "weighting_response",
]

_WEIGHTINGS_ASSET = "metrics/iso2631_weightings.toml"
_DIGITAL_ASSET = "metrics/iso2631_digital.toml"

#: Weightings with an Annex A definition in assets/metrics/iso2631_weightings.toml.
WEIGHTINGS: tuple[str, ...] = ("Wk", "Wd", "Wc", "We")
#: Seated person, seat surface (ISO 2631-1 8.2.2): x and y with Wd, z with Wk.
AXES: tuple[str, str, str] = ("x", "y", "z")
SEAT_WEIGHTINGS: tuple[str, str, str] = ("Wd", "Wd", "Wk")


# ----------------------------------------------------------------------------------------------
# Parameters (data in assets/metrics)
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class WeightingParams:
    """ISO 2631-1 Annex A parameters of one weighting; ``None`` is the standard's 'infinity'
    (f3 = None: Ht has no numerator zero; f4 = None: no Ht; f5..q6 = None: Hs = 1)."""

    f1: float = field(metadata=unit("Hz", "band-limit high-pass corner"))
    f2: float = field(metadata=unit("Hz", "band-limit low-pass corner"))
    f3: float | None = field(default=None, metadata=unit("Hz", "a-v transition zero"))
    f4: float | None = field(default=None, metadata=unit("Hz", "a-v transition pole pair"))
    q4: float | None = field(default=None, metadata=unit("-", "a-v transition quality factor"))
    f5: float | None = field(default=None, metadata=unit("Hz", "upward step zero pair"))
    q5: float | None = field(default=None, metadata=unit("-", "upward step zero quality"))
    f6: float | None = field(default=None, metadata=unit("Hz", "upward step pole pair"))
    q6: float | None = field(default=None, metadata=unit("-", "upward step pole quality"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_positive(self, "f1", "f2", "f3", "f4", "q4", "f5", "q5", "f6", "q6")
        if not self.f1 < self.f2:
            raise ValueError(f"WeightingParams.f1 must be < f2, got {self.f1!r} >= {self.f2!r}")
        if (self.f4 is None) != (self.q4 is None) or (self.f3 is not None and self.f4 is None):
            raise ValueError("WeightingParams: f4 and q4 go together, and f3 needs f4")
        step = (self.f5, self.q5, self.f6, self.q6)
        if any(v is None for v in step) and not all(v is None for v in step):
            raise ValueError("WeightingParams: f5, q5, f6, q6 must be all given or all None")

    def analog_zpk(self, band_limited: bool = True) -> tuple[np.ndarray, np.ndarray, float]:
        """Zeros, poles [rad/s] and gain of H(s) = Hh Hl Ht Hs (Annex A, Eqs. A.1-A.4)."""
        w = 2.0 * math.pi
        zeros: list[complex] = [0.0, 0.0]  # Hh = s^2 / (s^2 + sqrt2 w1 s + w1^2)
        poles = list(_pair(w * self.f1, 1.0 / math.sqrt(2.0)))
        gain = 1.0
        if band_limited:  # Hl = w2^2 / (s^2 + sqrt2 w2 s + w2^2)
            poles += _pair(w * self.f2, 1.0 / math.sqrt(2.0))
            gain *= (w * self.f2) ** 2
        if self.f4 is not None:  # Ht = (w4^2 / w3) (s + w3) / (s^2 + w4/Q4 s + w4^2)
            poles += _pair(w * self.f4, self.q4)
            gain *= (w * self.f4) ** 2
            if self.f3 is not None:
                zeros.append(-w * self.f3)
                gain /= w * self.f3
        if self.f5 is not None:  # Hs: (w5/w6)^2 cancels the leading coefficients, gain 1
            zeros += _pair(w * self.f5, self.q5)
            poles += _pair(w * self.f6, self.q6)
        return np.asarray(zeros, dtype=complex), np.asarray(poles, dtype=complex), gain


def _pair(w0: float, q: float) -> list[complex]:
    """Roots of s^2 + (w0/q) s + w0^2, complex pair for q > 1/2."""
    r = np.roots([1.0, w0 / q, w0 * w0])
    return [complex(x) for x in r]


@dataclass(frozen=True)
class DesignSettings:
    """Digital-weighting design and acceptance settings (assets/metrics/iso2631_digital.toml)."""

    tolerance: float = field(metadata=unit("-", "max relative magnitude error in the band"))
    band_low: float = field(metadata=unit("Hz", "lower end of the checked band"))
    band_high_fraction: float = field(metadata=unit("-", "upper end of the band / fs"))
    check_points: int = field(metadata=unit("-", "log-spaced check frequencies"))
    fit_low: float = field(metadata=unit("Hz", "lowest fit frequency"))
    fit_high_fraction: float = field(metadata=unit("-", "highest fit frequency / fs"))
    fit_points: int = field(metadata=unit("-", "log-spaced fit frequencies"))
    extra_zeros: int = field(metadata=unit("-", "fitted zeros replacing the zeros at infinity"))
    fs_min: float = field(metadata=unit("Hz", "lowest supported sample rate"))
    fs_max: float = field(metadata=unit("Hz", "highest supported sample rate"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        if not 0.0 < self.tolerance < 1.0:
            raise ValueError(f"DesignSettings.tolerance must be in (0, 1), got {self.tolerance!r}")
        if not 0.0 < self.fit_low < self.band_low:
            raise ValueError("DesignSettings: need 0 < fit_low < band_low")
        if not 0.0 < self.band_high_fraction <= self.fit_high_fraction < 0.5:
            raise ValueError(
                "DesignSettings: need 0 < band_high_fraction <= fit_high_fraction < 0.5"
            )
        for n in ("check_points", "fit_points", "extra_zeros"):
            v = getattr(self, n)
            if not (isinstance(v, int) and v >= 1):
                raise ValueError(f"DesignSettings.{n} must be an integer >= 1, got {v!r}")
        if self.fit_points < 4 * (self.extra_zeros + 1):
            raise ValueError("DesignSettings.fit_points must be >= 4 (extra_zeros + 1)")
        if not 2.5 * self.band_low < self.fs_min < self.fs_max:
            raise ValueError("DesignSettings: need 2.5 band_low < fs_min < fs_max")


@cache
def weighting_params(name: str) -> WeightingParams:
    """Annex A parameters of weighting ``name`` (one of :data:`WEIGHTINGS`)."""
    return from_asset(WeightingParams, _WEIGHTINGS_ASSET, table=_check_name(name))


@lru_cache(maxsize=1)
def _design_settings() -> DesignSettings:
    return from_asset(DesignSettings, _DIGITAL_ASSET)


def _check_name(name: str) -> str:
    if name not in WEIGHTINGS:
        raise ValueError(f"name must be one of {list(WEIGHTINGS)}, got {name!r}")
    return name


def check_fs(fs) -> float:
    """A sample rate [Hz] the digital weightings are designed for (``ValueError`` naming ``fs``)."""
    s = _design_settings()
    return scalar_in_range("fs", fs, s.fs_min, s.fs_max)


# ----------------------------------------------------------------------------------------------
# Analog weightings
# ----------------------------------------------------------------------------------------------


def _zpk_response(z, p, k, s):
    h = np.full(s.shape, k, dtype=complex)
    for zi in z:
        h *= s - zi
    for pi in p:
        h /= s - pi
    return h


def weighting_response(name: str, f, *, band_limited: bool = True) -> np.ndarray:
    """Complex analog response H(j 2 pi f) of weighting ``name`` at frequencies ``f`` [Hz]."""
    z, p, k = weighting_params(name).analog_zpk(band_limited)
    f = finite_array("f", f, nonnegative=True)
    return _zpk_response(z, p, k, 2j * math.pi * f)


def weighting_magnitude(name: str, f, *, band_limited: bool = True) -> np.ndarray:
    """|W(f)| of the ISO 2631-1 Annex A weighting ``name`` at frequencies ``f`` [Hz] (>= 0).

    ``band_limited=False`` drops the 100 Hz low-pass Hl (the 0.4 Hz high-pass Hh is part of
    every weighting's definition and is always kept).
    """
    return np.abs(weighting_response(name, f, band_limited=band_limited))


# ----------------------------------------------------------------------------------------------
# Digital weightings
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DigitalWeighting:
    """A digital weighting filter: second-order sections and its verified magnitude error."""

    name: str
    fs: float  # [Hz]
    band_limited: bool
    sos: np.ndarray  # (n_sections, 6), a0 = 1, read-only
    max_error: float  # max | |H_d| / |H_a| - 1 | over [band_low, band_high_fraction fs]
    band: tuple[float, float]  # [Hz]

    def __post_init__(self) -> None:
        _check_name(self.name)
        if self.sos.ndim != 2 or self.sos.shape[1] != 6 or not np.all(np.isfinite(self.sos)):
            raise ValueError(f"DigitalWeighting.sos must be a finite (n, 6) array, got {self.sos}")
        if not np.allclose(self.sos[:, 3], 1.0):
            raise ValueError("DigitalWeighting.sos must have a0 = 1")
        if not 0.0 <= self.max_error < 1.0:
            raise ValueError(f"DigitalWeighting.max_error must be in [0, 1), got {self.max_error}")
        self.sos.flags.writeable = False

    def magnitude(self, f) -> np.ndarray:
        """|H_d(exp(j 2 pi f / fs))| at frequencies ``f`` [Hz]."""
        f = finite_array("f", f, nonnegative=True)
        _, h = _signal.sosfreqz(self.sos, worN=np.atleast_1d(f), fs=self.fs)
        return np.abs(h).reshape(f.shape)

    def relative_error(self, f) -> np.ndarray:
        """|H_d| / |H_a| - 1 at ``f`` [Hz] (the analog response includes band limiting if the
        design does)."""
        ha = weighting_magnitude(self.name, f, band_limited=self.band_limited)
        return self.magnitude(f) / ha - 1.0


def _unit_circle_product(roots: np.ndarray, zinv: np.ndarray) -> np.ndarray:
    # prod (1 - r z^-1) factor by factor: expanding roots clustered at z = 1 (0.4 Hz poles at
    # fs = 20 kHz sit at 0.99991) into one polynomial would lose most significant digits.
    out = np.ones_like(zinv)
    for r in roots:
        out = out * (1.0 - r * zinv)
    return out


@lru_cache(maxsize=64)
def _design(name: str, fs: float, band_limited: bool) -> DigitalWeighting:
    s = _design_settings()
    za, pa, _ = weighting_params(name).analog_zpk(band_limited)
    t = 1.0 / fs  # [s]
    zd, pd = np.exp(za * t), np.exp(pa * t)  # matched z-transform of finite zeros and poles
    f = np.geomspace(s.fit_low, s.fit_high_fraction * fs, s.fit_points)
    omega = 2.0 * math.pi * f / fs  # [rad/sample]
    zinv = np.exp(-1j * omega)
    # Power response the fitted factor C must supply: |C|^2 = |H_a|^2 |A|^2 / |B_fixed|^2.
    target = (
        np.abs(weighting_response(name, f, band_limited=band_limited)) ** 2
        * np.abs(_unit_circle_product(pd, zinv)) ** 2
        / np.abs(_unit_circle_product(zd, zinv)) ** 2
    )
    # |C|^2 = r0 + 2 sum_k r_k cos(k omega) is linear in r: relative least squares.
    m = s.extra_zeros
    basis = np.column_stack(
        [np.ones_like(omega)] + [2.0 * np.cos(k * omega) for k in range(1, m + 1)]
    )
    r, *_ = np.linalg.lstsq(basis / target[:, None], np.ones_like(omega), rcond=None)
    # Spectral factorisation: the palindromic polynomial's roots come in pairs (rho, 1/rho*);
    # the m inside the unit circle give the minimum-phase factor.
    roots = np.roots(np.concatenate([r[:0:-1], r]))
    fitted = roots[np.argsort(np.abs(roots))][:m]
    c = _unit_circle_product(fitted, zinv)
    gain = float(np.exp(np.mean(0.5 * np.log(target) - np.log(np.abs(c)))))
    zeros = np.concatenate([zd, fitted])
    n = max(len(zeros), len(pd))  # H = g prod(1 - z_i/z) / prod(1 - p_i/z): pad at the origin
    zeros = np.concatenate([zeros, np.zeros(n - len(zeros))])
    poles = np.concatenate([pd, np.zeros(n - len(pd))])
    sos = _signal.zpk2sos(zeros, poles, gain)
    band = (s.band_low, s.band_high_fraction * fs)
    fc = np.geomspace(*band, s.check_points)
    _, h = _signal.sosfreqz(sos, worN=fc, fs=fs)
    err = float(
        np.max(np.abs(np.abs(h) / weighting_magnitude(name, fc, band_limited=band_limited) - 1.0))
    )
    if not err <= s.tolerance:
        raise ValueError(
            f"fs = {fs:g} Hz: the digital {name} deviates {100 * err:.2f} % from the analog "
            f"response (tolerance {100 * s.tolerance:g} %); use fs in [{s.fs_min:g}, {s.fs_max:g}]"
        )
    return DigitalWeighting(name, fs, band_limited, np.ascontiguousarray(sos), err, band)


def design_filter(name: str, fs, *, band_limited: bool = True) -> DigitalWeighting:
    """The digital weighting ``name`` at sample rate ``fs`` [Hz] (cached per (name, fs))."""
    return _design(_check_name(name), check_fs(fs), bool(band_limited))


def weighted(signal, fs, name: str, *, band_limited: bool = True, axis: int = -1) -> np.ndarray:
    """Frequency-weighted acceleration [m/s^2] of ``signal`` [m/s^2] sampled at ``fs`` [Hz].

    The filter starts at rest at the first sample (see the module notes), so offsets such as
    gravity do not excite it. Works along ``axis``; an empty signal gives an empty result.
    """
    x = finite_array("signal", signal)
    design = design_filter(name, fs, band_limited=band_limited)
    if x.ndim == 0:
        raise ValueError(f"signal must be an array of samples, got a scalar {signal!r}")
    if x.shape[axis] == 0:
        return np.zeros_like(x)
    x0 = np.take(x, [0], axis=axis)
    # sosfilt needs a writable coefficient buffer; the design's array is read-only.
    return _signal.sosfilt(design.sos.copy(), x - x0, axis=axis)


class WeightingFilter:
    """Streaming form of :func:`weighted` for one channel: :meth:`step` per sample, :meth:`process`
    per chunk, freely mixed; the output equals ``weighted`` on the concatenated input.

    :meth:`step` runs the same direct-form-II-transposed recursion as ``scipy.signal.sosfilt``
    in plain Python floats (a few microseconds, no array overhead); :meth:`process` calls
    ``sosfilt`` with the carried state.
    """

    __slots__ = ("_coef", "_sos", "_x0", "_z", "design")

    def __init__(self, name: str, fs, *, band_limited: bool = True) -> None:
        self.design = design_filter(name, fs, band_limited=band_limited)
        self._sos = self.design.sos.copy()  # writable, as sosfilt requires
        self._coef = tuple(
            (float(b0), float(b1), float(b2), float(a1), float(a2))
            for b0, b1, b2, _, a1, a2 in self.design.sos
        )
        self.reset()

    def reset(self) -> None:
        """Forget the history; the next sample is taken as the rest value."""
        self._x0: float | None = None
        self._z = [0.0] * (2 * len(self._coef))

    def step(self, x: float) -> float:
        """Weighted value of one sample ``x`` [m/s^2] (must be finite; not re-checked here,
        :class:`ComfortMeter` checks its inputs)."""
        if self._x0 is None:
            self._x0 = float(x)
        x = x - self._x0
        z = self._z
        i = 0
        for b0, b1, b2, a1, a2 in self._coef:
            y = b0 * x + z[i]
            z[i] = b1 * x - a1 * y + z[i + 1]
            z[i + 1] = b2 * x - a2 * y
            x = y
            i += 2
        return x

    def process(self, x) -> np.ndarray:
        """Weighted values of a chunk ``x`` [m/s^2] (1-D)."""
        x = finite_array("x", x)
        if x.ndim != 1:
            raise ValueError(f"x must be 1-D, got shape {x.shape}")
        if x.size == 0:
            return x.copy()
        if self._x0 is None:
            self._x0 = float(x[0])
        zi = np.asarray(self._z, dtype=float).reshape(-1, 2)
        y, zf = _signal.sosfilt(self._sos, x - self._x0, zi=zi)
        self._z = zf.ravel().tolist()
        return y
