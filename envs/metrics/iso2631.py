"""Whole-body vibration for ride comfort after ISO 2631-1:1997.

Frequency weightings (Annex A), their digital realisation, and the evaluation of the weighted
acceleration: r.m.s. ``a_w`` (6.1), total value ``a_v`` (8.2), crest factor (6.2), running r.m.s.
MTVV (6.3.1), vibration dose value VDV (6.3.2), vibration level ``L_aw`` and the comfort scale
(Annex C). Batch functions work on whole records; :class:`WeightingFilter` and
:class:`ComfortMeter` give the same numbers online, one physics step at a time.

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

from truckgym.assets import load_toml
from truckgym.envs.metrics import _fast
from truckgym.envs.params import check_fields_finite, check_positive, from_asset, unit
from truckgym.envs.validation import finite_array, scalar_in_range

__all__ = [
    "AXES",
    "COMFORT_LABELS",
    "SEAT_WEIGHTINGS",
    "WEIGHTINGS",
    "ComfortMeter",
    "ComfortResult",
    "DesignSettings",
    "DigitalWeighting",
    "EvaluationParams",
    "WeightingFilter",
    "WeightingParams",
    "comfort_label",
    "crest_factor",
    "design_filter",
    "evaluate",
    "evaluation_params",
    "level_db",
    "mtvv",
    "rms",
    "total_value",
    "vdv",
    "weighted",
    "weighting_magnitude",
    "weighting_params",
    "weighting_response",
]

_WEIGHTINGS_ASSET = "metrics/iso2631_weightings.toml"
_EVALUATION_ASSET = "metrics/iso2631_evaluation.toml"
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
class EvaluationParams:
    """ISO 2631-1 evaluation constants (assets/metrics/iso2631_evaluation.toml)."""

    k_comfort_x: float = field(metadata=unit("-", "comfort multiplying factor, x"))
    k_comfort_y: float = field(metadata=unit("-", "comfort multiplying factor, y"))
    k_comfort_z: float = field(metadata=unit("-", "comfort multiplying factor, z"))
    k_health_x: float = field(metadata=unit("-", "health multiplying factor, x"))
    k_health_y: float = field(metadata=unit("-", "health multiplying factor, y"))
    k_health_z: float = field(metadata=unit("-", "health multiplying factor, z"))
    mtvv_window: float = field(metadata=unit("s", "running r.m.s. integration time"))
    crest_factor_limit: float = field(metadata=unit("-", "basic method valid up to this"))
    mtvv_ratio_limit: float = field(metadata=unit("-", "MTVV / a_w above which 6.3 applies"))
    vdv_ratio_limit: float = field(metadata=unit("-", "VDV / (a_w T^1/4) limit"))
    reference_acceleration: float = field(metadata=unit("m/s^2", "L_aw reference value"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_positive(self, *self.__dataclass_fields__)

    def factors(self, kind: str) -> tuple[float, float, float]:
        if kind == "comfort":
            return (self.k_comfort_x, self.k_comfort_y, self.k_comfort_z)
        if kind == "health":
            return (self.k_health_x, self.k_health_y, self.k_health_z)
        raise ValueError(f"factors must be 'comfort', 'health' or 3 numbers, got {kind!r}")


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
def evaluation_params() -> EvaluationParams:
    """The evaluation constants shipped in assets/metrics/iso2631_evaluation.toml."""
    return from_asset(EvaluationParams, _EVALUATION_ASSET)


@lru_cache(maxsize=1)
def _design_settings() -> DesignSettings:
    return from_asset(DesignSettings, _DIGITAL_ASSET)


@lru_cache(maxsize=1)
def _comfort_scale() -> tuple[tuple[str, ...], np.ndarray]:
    scale = load_toml(_EVALUATION_ASSET)["comfort_scale"]
    labels, lower = tuple(scale["labels"]), np.asarray(scale["lower"], dtype=float)
    if scale.get("unit") != "m/s^2" or len(labels) != len(lower) or lower[0] != 0.0:
        raise ValueError(f"{_EVALUATION_ASSET}: malformed [comfort_scale]")
    if not np.all(np.diff(lower) > 0.0):
        raise ValueError(f"{_EVALUATION_ASSET}: comfort_scale.lower must increase")
    return labels, lower


#: The ISO 2631-1 Annex C reactions, least to most severe.
COMFORT_LABELS: tuple[str, ...] = _comfort_scale()[0]


def _check_name(name: str) -> str:
    if name not in WEIGHTINGS:
        raise ValueError(f"name must be one of {list(WEIGHTINGS)}, got {name!r}")
    return name


def _check_fs(fs) -> float:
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
    return _design(_check_name(name), _check_fs(fs), bool(band_limited))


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


# ----------------------------------------------------------------------------------------------
# Evaluation of weighted accelerations
# ----------------------------------------------------------------------------------------------


def _weighted_1d(name: str, a) -> np.ndarray:
    a = finite_array(name, a)
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array of samples, got shape {a.shape}")
    return a


def rms(a_w) -> float:
    """r.m.s. [m/s^2] of a weighted acceleration (ISO 2631-1 Eq. 1); 0 for an empty record."""
    a = _weighted_1d("a_w", a_w)
    return math.sqrt(float(np.dot(a, a)) / a.size) if a.size else 0.0


def crest_factor(a_w) -> float:
    """Peak |a_w(t)| / r.m.s. (ISO 2631-1 6.2.1); 0 for a record without vibration."""
    a = _weighted_1d("a_w", a_w)
    r = rms(a)
    return float(np.max(np.abs(a))) / r if r > 0.0 else 0.0


def vdv(a_w, fs) -> float:
    """Vibration dose value (int a_w^4 dt)^(1/4) [m/s^1.75] (ISO 2631-1 Eq. 6), rectangle rule."""
    a = _weighted_1d("a_w", a_w)
    fs = scalar_in_range("fs", fs, 0.0, lo_open=True)
    return (float(np.sum(a**4)) / fs) ** 0.25


def _window_samples(fs: float, window: float) -> int:
    n = round(window * fs)
    if n < 1:
        raise ValueError(f"window must be >= 1/fs = {1.0 / fs:g} s, got {window!r}")
    return n


def mtvv(a_w, fs, window: float | None = None) -> float:
    """Maximum transient vibration value [m/s^2]: the largest running r.m.s. with linear
    integration over ``window`` [s] (default 1 s, ISO 2631-1 Eq. 4), evaluated at every sample.

    Samples before the record count as zero (the weighted signal of a system at rest), so a
    record shorter than the window gives sqrt(sum a^2 / N), never more than its windowed
    value would be.
    """
    a = _weighted_1d("a_w", a_w)
    fs = scalar_in_range("fs", fs, 0.0, lo_open=True)
    if window is None:
        window = evaluation_params().mtvv_window
    window = scalar_in_range("window", window, 0.0, lo_open=True)
    n = _window_samples(fs, window)
    if a.size == 0:
        return 0.0
    return math.sqrt(max(_max_window_sum(a * a, n), 0.0) / n)


def _max_window_sum(sq: np.ndarray, n: int) -> float:
    cs = np.cumsum(sq)
    sums = cs.copy()
    sums[n:] -= cs[:-n]
    return float(np.max(sums))


def total_value(a_w, factors="comfort") -> float:
    """Vibration total value a_v = sqrt(sum (k_i a_wi)^2) [m/s^2] (ISO 2631-1 Eq. 10).

    ``factors``: ``"comfort"`` (seat surface kx = ky = kz = 1), ``"health"`` (1.4, 1.4, 1) or
    three numbers.
    """
    a = finite_array("a_w", a_w, nonnegative=True)
    k = _factors(factors)
    if a.shape != (3,):
        raise ValueError(f"a_w must hold the 3 axis values (x, y, z), got shape {a.shape}")
    return math.sqrt(float(np.sum((k * a) ** 2)))


def _factors(factors) -> np.ndarray:
    if isinstance(factors, str):
        return np.asarray(evaluation_params().factors(factors))
    k = finite_array("factors", factors, nonnegative=True)
    if k.shape != (3,):
        raise ValueError(f"factors must be 'comfort', 'health' or 3 numbers, got {factors!r}")
    return k


def level_db(a_w) -> float | np.ndarray:
    """Weighted vibration level L_aw = 20 log10(a_w / 1e-6 m/s^2) [dB]; -inf for a_w = 0."""
    a = finite_array("a_w", a_w, nonnegative=True)
    ref = evaluation_params().reference_acceleration
    with np.errstate(divide="ignore"):
        out = 20.0 * np.log10(a / ref)
    return float(out) if out.ndim == 0 else out


def comfort_label(a_v) -> str:
    """ISO 2631-1 Annex C reaction for a total value ``a_v`` [m/s^2].

    The standard's bands overlap (0.315-0.63, 0.5-1, 0.8-1.6, 1.25-2.5, > 2); the label switches
    at the *lower* bound of each band, i.e. a value gets the most severe reaction whose band
    contains it: [0, 0.315) not, [0.315, 0.5) a little, [0.5, 0.8) fairly, [0.8, 1.25)
    uncomfortable, [1.25, 2) very, >= 2 extremely uncomfortable.
    """
    a = scalar_in_range("a_v", a_v, 0.0)
    labels, lower = _comfort_scale()
    return labels[int(np.searchsorted(lower, a, side="right")) - 1]


@dataclass(frozen=True)
class ComfortResult:
    """ISO 2631-1 evaluation of a seat record (tuples are per axis x, y, z)."""

    fs: float  # [Hz]
    n_samples: int
    factors: tuple[float, float, float]  # multiplying factors used for a_v and vdv_total
    a_w: tuple[float, float, float]  # weighted r.m.s. [m/s^2]
    peak: tuple[float, float, float]  # max |a_w(t)| [m/s^2]
    crest_factor: tuple[float, float, float]  # [-]
    mtvv: tuple[float, float, float]  # [m/s^2]
    vdv: tuple[float, float, float]  # [m/s^1.75]
    a_v: float  # total value with `factors` [m/s^2]
    vdv_total: float  # (sum (k_i VDV_i)^4)^(1/4) [m/s^1.75] (fourth-power analogue of a_v)
    l_aw: float  # 20 log10(a_v / 1e-6) [dB]; -inf without vibration
    label: str  # comfort reaction of the comfort total value (k = 1), Annex C

    def __post_init__(self) -> None:
        if not (self.fs > 0.0 and isinstance(self.n_samples, int) and self.n_samples >= 0):
            raise ValueError(
                f"ComfortResult: need fs > 0, n_samples >= 0, got {self.fs}, {self.n_samples}"
            )
        for name in ("factors", "a_w", "peak", "crest_factor", "mtvv", "vdv"):
            v = getattr(self, name)
            if len(v) != 3 or not all(math.isfinite(x) and x >= 0.0 for x in v):
                raise ValueError(f"ComfortResult.{name} must be 3 finite values >= 0, got {v!r}")
        for name in ("a_v", "vdv_total"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ValueError(f"ComfortResult.{name} must be finite and >= 0, got {v!r}")
        if math.isnan(self.l_aw) or self.l_aw == math.inf:
            raise ValueError(f"ComfortResult.l_aw must be a level or -inf, got {self.l_aw!r}")
        if self.label not in COMFORT_LABELS:
            raise ValueError(f"ComfortResult.label must be one of {COMFORT_LABELS}")

    @property
    def duration(self) -> float:
        """Record length [s]."""
        return self.n_samples / self.fs

    @property
    def l_aw_axes(self) -> tuple[float, float, float]:
        """Per-axis vibration levels [dB]."""
        return tuple(float(level_db(a)) for a in self.a_w)

    @property
    def additional_methods_advised(self) -> bool:
        """True if ISO 2631-1 6.3 asks for MTVV/VDV next to a_w: crest factor above 9 or the
        MTVV and VDV ratios of Eqs. (7)-(8) exceeded (the ratio limits are *unverified*)."""
        p = evaluation_params()
        t = self.duration
        for a, cf, m, v in zip(self.a_w, self.crest_factor, self.mtvv, self.vdv, strict=True):
            if a > 0.0 and (
                cf > p.crest_factor_limit
                or m / a > p.mtvv_ratio_limit
                or v / (a * t**0.25) > p.vdv_ratio_limit
            ):
                return True
        return False


def _result(fs, n, k, a_w, peak, mtvv_, vdv_) -> ComfortResult:
    comfort_k = np.asarray(evaluation_params().factors("comfort"))
    a_w_arr = np.asarray(a_w)
    a_v = math.sqrt(float(np.sum((k * a_w_arr) ** 2)))
    a_v_comfort = math.sqrt(float(np.sum((comfort_k * a_w_arr) ** 2)))
    crest = tuple(float(p / a) if a > 0.0 else 0.0 for p, a in zip(peak, a_w, strict=True))
    return ComfortResult(
        fs=float(fs),
        n_samples=int(n),
        factors=tuple(float(x) for x in k),
        a_w=tuple(float(x) for x in a_w),
        peak=tuple(float(x) for x in peak),
        crest_factor=crest,
        mtvv=tuple(float(x) for x in mtvv_),
        vdv=tuple(float(x) for x in vdv_),
        a_v=a_v,
        vdv_total=float(np.sum((k * np.asarray(vdv_)) ** 4)) ** 0.25,
        l_aw=float(level_db(a_v)),
        label=comfort_label(a_v_comfort),
    )


def _check_axes(ax, ay, az) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    arrays = tuple(finite_array(n, v) for n, v in (("ax", ax), ("ay", ay), ("az", az)))
    if any(a.ndim != 1 for a in arrays) or len({a.shape for a in arrays}) != 1:
        shapes = ", ".join(f"a{n} {a.shape}" for n, a in zip(AXES, arrays, strict=True))
        raise ValueError(f"ax, ay, az must be 1-D arrays of the same length, got {shapes}")
    return arrays


def evaluate(
    ax,
    ay,
    az,
    fs,
    *,
    factors="comfort",
    band_limited: bool = True,
    mtvv_window: float | None = None,
) -> ComfortResult:
    """ISO 2631-1 evaluation of seat accelerations ``ax, ay, az`` [m/s^2] (unweighted, vehicle
    axes, x forward, y left, z up; gravity may be included) sampled at ``fs`` [Hz].

    x and y are weighted with Wd, z with Wk (seated, seat surface). ``factors`` sets the
    multiplying factors for ``a_v``: ``"comfort"`` (default), ``"health"`` or three numbers; the
    comfort label always uses the comfort total value, as Annex C prescribes.
    """
    arrays = _check_axes(ax, ay, az)
    fs = _check_fs(fs)
    k = _factors(factors)
    if mtvv_window is None:
        mtvv_window = evaluation_params().mtvv_window
    mtvv_window = scalar_in_range("mtvv_window", mtvv_window, 0.0, lo_open=True)
    _window_samples(fs, mtvv_window)
    ws = [
        weighted(a, fs, w, band_limited=band_limited)
        for a, w in zip(arrays, SEAT_WEIGHTINGS, strict=True)
    ]
    n = arrays[0].size
    peak = [float(np.max(np.abs(w))) if n else 0.0 for w in ws]
    return _result(
        fs,
        n,
        k,
        [rms(w) for w in ws],
        peak,
        [mtvv(w, fs, mtvv_window) for w in ws],
        [vdv(w, fs) for w in ws],
    )


class ComfortMeter:
    """Online ISO 2631-1 evaluation at the seat, for use inside the environment.

    Call :meth:`update` once per physics step with the three seat accelerations [m/s^2], or
    :meth:`update_chunk` with arrays; both may be mixed. The weighted signal equals
    :func:`weighted` on the whole record, and :meth:`result` equals :func:`evaluate` on it (to
    rounding). Running values so far: :attr:`a_w`, :attr:`a_v`, :attr:`vdv`, :attr:`mtvv`.

    The three filters and the running sums are advanced by one compiled call per update
    (:func:`truckgym.envs.metrics._fast.meter_chunk`); :class:`WeightingFilter` is the same
    recursion for one channel.
    """

    def __init__(
        self,
        fs,
        *,
        factors="comfort",
        band_limited: bool = True,
        mtvv_window: float | None = None,
    ) -> None:
        self.fs = _check_fs(fs)
        self.factors = _factors(factors)
        if mtvv_window is None:
            mtvv_window = evaluation_params().mtvv_window
        self.mtvv_window = scalar_in_range("mtvv_window", mtvv_window, 0.0, lo_open=True)
        self._window = _window_samples(self.fs, self.mtvv_window)
        self._band_limited = bool(band_limited)
        self.filters = tuple(
            WeightingFilter(w, self.fs, band_limited=band_limited) for w in SEAT_WEIGHTINGS
        )
        n_sec = max(f.design.sos.shape[0] for f in self.filters)
        self._sos = np.tile(np.array([1.0, 0.0, 0.0, 1.0, 0.0, 0.0]), (3, n_sec, 1))
        for a, f in enumerate(self.filters):  # shorter filters: identity sections after theirs
            self._sos[a, : f.design.sos.shape[0]] = f.design.sos
        self._z = np.zeros((3, n_sec, 2))
        self._state = np.zeros((3, _fast.N_STATE))
        self._ring = np.zeros((3, self._window))
        self._ring_pos = np.zeros(1, dtype=np.int64)
        self._one = np.zeros((3, 1))
        self.reset()

    def reset(self) -> None:
        """Start a new record (new episode)."""
        self._z[:] = 0.0
        self._state[:] = 0.0
        self._ring[:] = 0.0
        self._ring_pos[0] = 0
        self._n = 0

    @property
    def n_samples(self) -> int:
        return self._n

    @property
    def _wsum(self) -> np.ndarray:
        """Sum of the squared weighted values in the current MTVV window, per axis."""
        return self._state[:, _fast.WSUM].copy()

    def update(self, ax: float, ay: float, az: float) -> tuple[float, float, float]:
        """Add one seat sample [m/s^2]; returns the weighted (x, y, z) accelerations [m/s^2]."""
        ax, ay, az = float(ax), float(ay), float(az)
        if not (math.isfinite(ax) and math.isfinite(ay) and math.isfinite(az)):
            bad = [n for n, v in (("ax", ax), ("ay", ay), ("az", az)) if not math.isfinite(v)]
            raise ValueError(
                f"{', '.join(bad)} must be finite, got ax={ax!r}, ay={ay!r}, az={az!r}"
            )
        x = self._one
        x[0, 0], x[1, 0], x[2, 0] = ax, ay, az
        out = np.empty((3, 1))
        _fast.meter_chunk(x, self._sos, self._z, self._state, self._ring, self._ring_pos, out)
        self._n += 1
        return float(out[0, 0]), float(out[1, 0]), float(out[2, 0])

    def update_chunk(self, ax, ay, az) -> np.ndarray:
        """Add a chunk of seat samples (1-D arrays of equal length, [m/s^2]); returns the
        weighted accelerations, shape (3, n)."""
        x = np.stack(_check_axes(ax, ay, az))
        out = np.empty_like(x)
        _fast.meter_chunk(x, self._sos, self._z, self._state, self._ring, self._ring_pos, out)
        self._n += x.shape[1]
        return out

    @property
    def a_w(self) -> tuple[float, float, float]:
        """Weighted r.m.s. so far per axis [m/s^2]."""
        n = self._n
        return tuple(math.sqrt(v / n) if n else 0.0 for v in self._state[:, _fast.SUM2].tolist())

    @property
    def a_v(self) -> float:
        """Total value so far with this meter's factors [m/s^2]."""
        return math.sqrt(float(np.sum((self.factors * np.asarray(self.a_w)) ** 2)))

    @property
    def vdv(self) -> tuple[float, float, float]:
        """VDV so far per axis [m/s^1.75]."""
        return tuple((v / self.fs) ** 0.25 for v in self._state[:, _fast.SUM4].tolist())

    @property
    def mtvv(self) -> tuple[float, float, float]:
        """MTVV so far per axis [m/s^2]."""
        return tuple(
            math.sqrt(max(v, 0.0) / self._window) for v in self._state[:, _fast.MAX_WSUM].tolist()
        )

    def result(self) -> ComfortResult:
        """Evaluation of everything added since the last :meth:`reset`."""
        return _result(
            self.fs,
            self.n_samples,
            self.factors,
            self.a_w,
            self._state[:, _fast.PEAK].tolist(),
            self.mtvv,
            self.vdv,
        )
