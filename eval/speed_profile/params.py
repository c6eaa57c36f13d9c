"""The speed-limit profile's names and parameters: the criteria a limit can be bound by, the
columns of the two CSVs, and :class:`SignParams` (``assets/eval/speed_profile.toml``)."""

from __future__ import annotations

from dataclasses import dataclass, field

from truckgym.envs.params import check_positive, from_asset, unit

#: the criteria a segment's limit can be bound by, and ``cap`` when none binds
CRITERIA = ("brake", "stop", "stability", "curve", "comfort")
BINDING = (*CRITERIA, "cap")
ASSET = "eval/speed_profile.toml"

#: columns of speed_profile.csv (one row per station)
STATION_COLUMNS = (
    "station_m",
    "x_m",
    "y_m",
    "elevation_m",
    "grade",
    "curvature_1pm",
    "cross_slope",
    "drive_speed_kmh",
    "drive_brake_temperature_c",
    "drive_ltr",
    *(f"limit_{c}_kmh" for c in CRITERIA),
    "cap_kmh",
    "limit_kmh",
    "binding",
    "advised_kmh",
    "sign_kmh",
    "sign_binding",
    "cross_check_speed_kmh",
    "cross_check_brake_temperature_c",
    "verify_speed_kmh",
    "verify_brake_temperature_c",
)
#: columns of speed_signs.csv (one row per signed segment)
SEGMENT_COLUMNS = (
    "segment",
    "start_m",
    "end_m",
    "length_m",
    "sign_kmh",
    "binding",
    "advised_min_kmh",
    "cross_check_kmh",
    "lowered_steps",
    "mean_grade",
    "min_radius_m",
    "verify_max_speed_kmh",
    "verify_max_overspeed_kmh",
    "verify_max_brake_temperature_c",
    "verify_max_ltr",
    "stop_station_m",
    "stop_margin_m",
    "ok",
    "violations",
)


@dataclass(frozen=True, kw_only=True)
class SignParams:
    """How limits become signs (``assets/eval/speed_profile.toml``)."""

    sign_step: float = field(metadata=unit("km/h", "speed-limit sign step"))
    min_sign_speed: float = field(metadata=unit("km/h", "slowest sign posted"))
    max_sign_speed: float = field(metadata=unit("km/h", "legal truck maximum"))
    cap_at_design_speed: bool = field(metadata=unit("-", "never above the design speed"))
    min_segment_length: float = field(metadata=unit("m", "shortest signed segment"))
    station_step: float = field(metadata=unit("m", "station grid"))
    speed_resolution: float = field(metadata=unit("km/h", "speed grid of the checks"))
    sign_deceleration: float = field(metadata=unit("m/s^2", "slowing after a sign"))
    ltr_design: float = field(metadata=unit("-", "steady |LTR| a limit may give"))
    ltr_fit_min_accel: float = field(metadata=unit("m/s^2", "samples that fit LTR/a_y"))
    roll_amplification: float = field(metadata=unit("-", "LTR over the rigid-body value"))
    comfort_exponent: float = field(metadata=unit("-", "a_w ~ speed^exponent"))
    comfort_window: float = field(metadata=unit("m", "a_w averaging window"))
    abs_adhesion_utilisation: float = field(metadata=unit("-", "share of peak friction"))
    initial_speed: float = field(metadata=unit("km/h", "speed the drives start at"))
    stop_checks: int = field(metadata=unit("-", "simulated emergency stops"))
    max_iterations: int = field(metadata=unit("-", "verification drives at most"))

    def __post_init__(self) -> None:
        check_positive(
            self,
            "sign_step",
            "min_sign_speed",
            "max_sign_speed",
            "min_segment_length",
            "station_step",
            "speed_resolution",
            "sign_deceleration",
            "ltr_design",
            "ltr_fit_min_accel",
            "roll_amplification",
            "comfort_exponent",
            "comfort_window",
            "abs_adhesion_utilisation",
            "initial_speed",
            "max_iterations",
        )
        if not 0 < self.min_sign_speed <= self.max_sign_speed <= 120.0:
            raise ValueError(
                "SignParams: need 0 < min_sign_speed <= max_sign_speed <= 120 km/h, "
                f"got {self.min_sign_speed!r}, {self.max_sign_speed!r}"
            )
        for name in ("min_sign_speed", "max_sign_speed"):
            v = getattr(self, name)
            if abs(v / self.sign_step - round(v / self.sign_step)) > 1e-9:
                raise ValueError(
                    f"SignParams.{name} must be a multiple of sign_step "
                    f"{self.sign_step:g} km/h, got {v!r}"
                )
        if not self.ltr_design < 1.0:
            raise ValueError(f"SignParams.ltr_design must be in (0, 1), got {self.ltr_design!r}")
        if not self.abs_adhesion_utilisation <= 1.0:
            raise ValueError(
                "SignParams.abs_adhesion_utilisation must be in (0, 1], got "
                f"{self.abs_adhesion_utilisation!r}"
            )
        for name in ("stop_checks", "max_iterations"):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < 0:
                raise ValueError(f"SignParams.{name} must be an integer >= 0, got {v!r}")

    @classmethod
    def from_asset(cls, **overrides) -> SignParams:
        return from_asset(cls, ASSET, **overrides)
