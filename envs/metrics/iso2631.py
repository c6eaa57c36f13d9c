"""Whole-body vibration for ride comfort after ISO 2631-1:1997.

Frequency weightings (Annex A), their digital realisation, and the evaluation of the weighted
acceleration: r.m.s. ``a_w`` (6.1), total value ``a_v`` (8.2), crest factor (6.2), running r.m.s.
MTVV (6.3.1), vibration dose value VDV (6.3.2), vibration level ``L_aw`` and the comfort scale
(Annex C). Batch functions work on whole records; :class:`WeightingFilter` and
:class:`ComfortMeter` give the same numbers online, one physics step at a time. The frequency
weightings and their digital filters are :mod:`truckgym.envs.metrics.weighting` (re-exported
here).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from truckgym.envs.metrics import _fast
from truckgym.envs.metrics.comfort_results import (
    COMFORT_LABELS,
    ComfortResult,
    EvaluationParams,
    comfort_label,
    evaluation_params,
    level_db,
)
from truckgym.envs.metrics.weighting import (
    AXES,
    SEAT_WEIGHTINGS,
    WEIGHTINGS,
    DesignSettings,
    DigitalWeighting,
    WeightingFilter,
    WeightingParams,
    check_fs,
    design_filter,
    weighted,
    weighting_magnitude,
    weighting_params,
    weighting_response,
)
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
    fs = check_fs(fs)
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
    rounding). Running values so far: :attr:`a_w`, :attr:`a_v`, :attr:`vdv`, :attr:`mtvv`;
    with ``running_chunks``, :attr:`a_v_running` over the last that many updates (the
    environments' 1 s window of control steps).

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
        running_chunks: int | None = None,
    ) -> None:
        self.fs = check_fs(fs)
        self.factors = _factors(factors)
        if running_chunks is not None and (
            isinstance(running_chunks, bool)
            or not isinstance(running_chunks, int)
            or running_chunks < 1
        ):
            raise ValueError(
                f"running_chunks must be an integer >= 1 or None, got {running_chunks!r}"
            )
        self.running_chunks = running_chunks
        # per update: (sum over its samples of the k^2-weighted squares, its sample count)
        self._chunks = deque(maxlen=running_chunks or 1)
        self._k2 = (self.factors**2).tolist()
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
        self._chunks.clear()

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
        self._add_chunk(out)
        return float(out[0, 0]), float(out[1, 0]), float(out[2, 0])

    def update_chunk(self, ax, ay, az) -> np.ndarray:
        """Add a chunk of seat samples (1-D arrays of equal length, [m/s^2]); returns the
        weighted accelerations, shape (3, n)."""
        x = np.stack(_check_axes(ax, ay, az))
        out = np.empty_like(x)
        _fast.meter_chunk(x, self._sos, self._z, self._state, self._ring, self._ring_pos, out)
        self._n += x.shape[1]
        self._add_chunk(out)
        return out

    def _add_chunk(self, w: np.ndarray) -> None:
        if self.running_chunks is not None:
            sq = (w * w).sum(axis=1).tolist()
            self._chunks.append((sum(k * q for k, q in zip(self._k2, sq, strict=True)), w.shape[1]))

    @property
    def a_v_running(self) -> float:
        """Total value [m/s^2] of the r.m.s. over the last ``running_chunks`` updates (each
        :meth:`update_chunk` or :meth:`update` call is one; 0 before the first): a running
        r.m.s. at the caller's rate, such as the environment's 1 s window of control steps.
        Unlike :attr:`mtvv` it spans whole chunks and, until the window fills, divides by the
        samples it holds. ``ValueError`` if the meter was built without ``running_chunks``."""
        if self.running_chunks is None:
            raise ValueError("a_v_running needs a ComfortMeter built with running_chunks")
        c = self._chunks
        if not c:
            return 0.0
        return math.sqrt(sum(q for q, _ in c) / sum(m for _, m in c))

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
