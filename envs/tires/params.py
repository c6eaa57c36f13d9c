"""Tire and wheel parameter sets: frozen, validated dataclasses; the values live in assets/tires."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from truckgym.envs.params import (
    check_fields_finite,
    check_nonnegative,
    check_positive,
    from_asset,
    unit,
)
from truckgym.envs.validation import THETA_RANGE


@dataclass(frozen=True, kw_only=True)
class LuGreParams:
    """The 13 LuGre tire parameters of the seed paper (section 4.1) plus the Stribeck exponent.

    Stiffness and damping are normalised by the normal load, as in the seed's Eq. (17): a force
    is ``F_n * (delta0 * z + delta1 * dz/dt + delta2 * v_r)`` with the bristle deflection ``z``
    in metres. ``zeta_l`` and ``zeta_r`` are the inflection points of the trapezoidal pressure
    distribution (seed Eq. 16, Fig. 16) as fractions of the patch length, measured from the
    leading edge.
    """

    mu_cx: float = field(metadata=unit("-", "Coulomb (sliding) friction, longitudinal"))
    mu_cy: float = field(metadata=unit("-", "Coulomb (sliding) friction, lateral"))
    mu_sx: float = field(metadata=unit("-", "static friction, longitudinal"))
    mu_sy: float = field(metadata=unit("-", "static friction, lateral"))
    v_s: float = field(metadata=unit("m/s", "Stribeck velocity"))
    delta0_x: float = field(metadata=unit("1/m", "bristle stiffness per unit load, long."))
    delta0_y: float = field(metadata=unit("1/m", "bristle stiffness per unit load, lat."))
    delta1_x: float = field(metadata=unit("s/m", "bristle damping per unit load, long."))
    delta1_y: float = field(metadata=unit("s/m", "bristle damping per unit load, lat."))
    delta2_x: float = field(metadata=unit("s/m", "viscous friction per unit load, long."))
    delta2_y: float = field(metadata=unit("s/m", "viscous friction per unit load, lat."))
    zeta_l: float = field(metadata=unit("-", "left trapezoid inflection / patch length"))
    zeta_r: float = field(metadata=unit("-", "right trapezoid inflection / patch length"))
    alpha_s: float = field(default=0.5, metadata=unit("-", "Stribeck exponent"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_positive(self, "mu_cx", "mu_cy", "v_s", "delta0_x", "delta0_y")
        check_nonnegative(self, "delta1_x", "delta1_y", "delta2_x", "delta2_y")
        for d in ("x", "y"):
            mc, ms = getattr(self, f"mu_c{d}"), getattr(self, f"mu_s{d}")
            if ms < mc:
                raise ValueError(
                    f"LuGreParams.mu_s{d} must be >= mu_c{d} (static friction is not below "
                    f"sliding friction), got mu_s{d}={ms!r} < mu_c{d}={mc!r}"
                )
        if not 0.0 <= self.zeta_l < self.zeta_r <= 1.0:
            raise ValueError(
                "LuGreParams.zeta_l, zeta_r must satisfy 0 <= zeta_l < zeta_r <= 1 (fractions "
                f"of the patch length), got zeta_l={self.zeta_l!r}, zeta_r={self.zeta_r!r}"
            )
        if not 0.0 < self.alpha_s <= 5.0:
            raise ValueError(f"LuGreParams.alpha_s must be in (0, 5], got {self.alpha_s!r}")

    # Per-direction arrays, index 0 = x (longitudinal), 1 = y (lateral).
    @property
    def mu_c(self) -> np.ndarray:
        return np.array([self.mu_cx, self.mu_cy])

    @property
    def mu_s(self) -> np.ndarray:
        return np.array([self.mu_sx, self.mu_sy])

    @property
    def delta0(self) -> np.ndarray:
        return np.array([self.delta0_x, self.delta0_y])

    @property
    def delta1(self) -> np.ndarray:
        return np.array([self.delta1_x, self.delta1_y])

    @property
    def delta2(self) -> np.ndarray:
        return np.array([self.delta2_x, self.delta2_y])

    @classmethod
    def from_asset(
        cls, name: str = "tires/truck_315_80R22.5_lugre.toml", **overrides
    ) -> LuGreParams:
        return from_asset(cls, name, **overrides)


@dataclass(frozen=True)
class WheelParams:
    """Rigid-ring wheel: what the spin equation needs."""

    radius: float = field(metadata=unit("m", "effective rolling radius"))
    spin_inertia: float = field(metadata=unit("kg m^2", "wheel + tire spin inertia"))
    rolling_resistance: float = field(metadata=unit("-", "rolling resistance coefficient f_r"))

    def __post_init__(self) -> None:
        check_fields_finite(self)
        check_positive(self, "radius", "spin_inertia")
        if not 0.0 <= self.rolling_resistance < 0.1:
            raise ValueError(
                "WheelParams.rolling_resistance must be in [0, 0.1), got "
                f"{self.rolling_resistance!r}"
            )

    @classmethod
    def from_asset(
        cls, name: str = "tires/truck_315_80R22.5_wheel.toml", **overrides
    ) -> WheelParams:
        return from_asset(cls, name, **overrides)


#: Names of the Pac2002 coefficients used by :mod:`truckgym.envs.tires.magic_formula`.
MF_COEFFICIENTS = (
    # longitudinal, pure and combined
    "PCX1 PDX1 PDX2 PEX1 PEX2 PEX3 PEX4 PKX1 PKX2 PKX3 PHX1 PHX2 PVX1 PVX2 "
    "RBX1 RBX2 RCX1 REX1 REX2 RHX1 "
    # lateral, pure and combined (camber terms omitted: the truck runs at zero camber)
    "PCY1 PDY1 PDY2 PEY1 PEY2 PEY3 PKY1 PKY2 PHY1 PHY2 PVY1 PVY2 "
    "RBY1 RBY2 RBY3 RCY1 REY1 REY2 RHY1 RHY2 RVY1 RVY2 RVY4 RVY5 RVY6 "
    # aligning
    "QBZ1 QBZ2 QBZ3 QBZ9 QBZ10 QCZ1 QDZ1 QDZ2 QDZ6 QDZ7 QEZ1 QEZ2 QEZ3 QEZ4 QHZ1 QHZ2 "
    "SSZ1 SSZ2"
).split()


@dataclass(frozen=True)
class MagicFormulaParams:
    """A Pac2002 (MF-Tyre 5.2 style) parameter set, in the .tir file's own sign convention
    (ISO-W / TYDEX: PKY1 < 0, so a positive slip angle gives a negative lateral force).

    ``coeffs`` maps each name of :data:`MF_COEFFICIENTS` to its value; ``fz_nominal`` is FNOMIN,
    ``unloaded_radius`` UNLOADED_RADIUS; ``lmux``, ``lmuy`` are the friction scaling factors that
    the road adhesion theta multiplies.
    """

    fz_nominal: float
    unloaded_radius: float
    coeffs: dict
    lmux: float = 1.0
    lmuy: float = 1.0
    lky: float = 1.0
    v_low: float = 1.0  # [m/s] slip denominators never fall below this (low-speed damping)
    name: str = ""

    def __post_init__(self) -> None:
        check_positive(self, "fz_nominal", "unloaded_radius", "lmux", "lmuy", "lky", "v_low")
        missing = [k for k in MF_COEFFICIENTS if k not in self.coeffs]
        if missing:
            raise ValueError(f"MagicFormulaParams.coeffs is missing {missing}")
        extra = sorted(set(self.coeffs) - set(MF_COEFFICIENTS))
        if extra:
            raise ValueError(f"MagicFormulaParams.coeffs has unknown names {extra}")
        for k, v in self.coeffs.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"MagicFormulaParams.coeffs[{k!r}] must be finite, got {v!r}")
        if self.coeffs["PDX1"] <= 0 or self.coeffs["PDY1"] <= 0:
            raise ValueError("MagicFormulaParams: PDX1 and PDY1 (peak friction) must be > 0")
        if self.coeffs["PKY1"] >= 0:
            raise ValueError(
                "MagicFormulaParams.coeffs['PKY1'] must be < 0 (.tir ISO-W sign convention)"
            )

    @classmethod
    def from_asset(cls, name: str = "tires/truck_315_80R22.5_pac2002.toml") -> MagicFormulaParams:
        from truckgym.assets import load_toml

        doc = load_toml(name)
        meta = doc.get("model", {})
        try:
            coeffs = {k: float(v) for k, v in doc["coefficients"].items()}
        except KeyError as exc:
            raise ValueError(f"{name}: no [coefficients] table") from exc
        return cls(
            fz_nominal=float(meta["FNOMIN"]),
            unloaded_radius=float(meta["UNLOADED_RADIUS"]),
            coeffs=coeffs,
            lmux=float(meta.get("LMUX", 1.0)),
            lmuy=float(meta.get("LMUY", 1.0)),
            lky=float(meta.get("LKY", 1.0)),
            v_low=float(meta.get("v_low", 1.0)),
            name=str(meta.get("name", name)),
        )


__all__ = ["MF_COEFFICIENTS", "THETA_RANGE", "LuGreParams", "MagicFormulaParams", "WheelParams"]
