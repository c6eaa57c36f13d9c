"""The ISO 2631-1 evaluation constants (``assets/metrics/iso2631_evaluation.toml``: the
multiplying factors, the MTVV window, the method-choice ratios, the Annex C comfort scale) and
the result of an evaluation (:class:`ComfortResult`). The evaluation itself is
:mod:`truckgym.envs.metrics.iso2631`, which re-exports these names."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from truckgym.assets import load_toml
from truckgym.envs.params import check_fields_finite, check_positive, from_asset, unit
from truckgym.envs.validation import finite_array, scalar_in_range

_EVALUATION_ASSET = "metrics/iso2631_evaluation.toml"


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


@lru_cache(maxsize=1)
def evaluation_params() -> EvaluationParams:
    """The evaluation constants shipped in assets/metrics/iso2631_evaluation.toml."""
    return from_asset(EvaluationParams, _EVALUATION_ASSET)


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
