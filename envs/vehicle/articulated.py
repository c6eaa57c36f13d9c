"""Tractor-semitrailer parameters (assets/vehicle/tractor_semitrailer.toml) and the quantities
derived from them.

As for the rigid truck (``params.py``), the rated payload is not a free input: it follows from
the design loads of the axle groups once the curb components are fixed. The semitrailer's
sprung body (deck and payload) rests on the kingpin and on its three axles, which share their
load equally (load-equalising suspension); the tractor carries the kingpin load at the fifth
wheel. With the kingpin at x_k (tractor frame), the trailer axles at x_k + a_i::

    kingpin load       K   = (design tractor load - tractor curb) g
    axle springs       3 S = (design trailer load - 3 m_axle) g
    trailer sprung     W_t = K + 3 S,   m_payload = W_t / g - m_body
    its CG             (x_t - x_k) W_t = S sum(a_i)            (moments about the kingpin)
    fifth wheel        the x_k that gives the steer axle its design load (lever rule on the
                       tractor's frame, cab and K between the steer axle and the tandem centre)

Another payload fraction scales the payload's mass in place; K, S and the tractor's axle loads
follow by the same statics.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np

from truckgym.envs.params import check_fields_finite, check_positive, from_asset, unit
from truckgym.envs.vehicle.params import PAYLOAD_RANGE, ChassisParams, G, TruckParams

#: fields shared with the rigid truck's TruckParams (the tractor's cab, axles, suspension)
_SHARED = tuple(f.name for f in fields(ChassisParams))
_VECTORS = {
    "design_loads": 3,
    "rear_track": 0,
    "trailer_body_cg": 2,
    "trailer_body_inertia": 3,
    "trailer_axle_x": 3,
    "trailer_axle_inertia": 3,
    "trailer_spring": 2,
    "trailer_damper": 4,
    "payload_box": 3,
}


def _tuple(obj, name: str, n: int) -> None:
    v = tuple(float(x) for x in np.atleast_1d(getattr(obj, name)))
    if len(v) != n:
        raise ValueError(f"{type(obj).__name__}.{name} must have {n} values, got {len(v)}")
    if not all(np.isfinite(v)):
        raise ValueError(f"{type(obj).__name__}.{name} must be finite")
    object.__setattr__(obj, name, v)


@dataclass(frozen=True, kw_only=True)
class ArticulatedParams(ChassisParams):
    """A 6x4 tractor (its fields as :class:`TruckParams`) and a tri-axle semitrailer."""

    design_loads: tuple = field(metadata=unit("kg", "steer axle, drive tandem, trailer axles"))
    rear_track: float = field(metadata=unit("m"))
    fifth_wheel_height: float = field(metadata=unit("m"))
    trailer_body_mass: float = field(metadata=unit("kg"))
    trailer_body_cg: tuple = field(metadata=unit("m"))
    trailer_body_inertia: tuple = field(metadata=unit("kg m^2"))
    trailer_axle_x: tuple = field(metadata=unit("m"))
    trailer_track: float = field(metadata=unit("m"))
    trailer_axle_mass: float = field(metadata=unit("kg"))
    trailer_axle_inertia: tuple = field(metadata=unit("kg m^2"))
    trailer_spring: tuple = field(metadata=unit("N/m, m"))
    trailer_damper: tuple = field(metadata=unit("N s/m, m, s/m, s/m"))
    payload_box: tuple = field(metadata=unit("m"))
    payload_height: float = field(metadata=unit("m"))
    #: fraction of the rated payload (not in the TOML: a vehicle config sets it)
    payload_fraction: float = field(default=1.0, metadata=unit("-", "0 empty, 1 rated"))

    def __post_init__(self) -> None:
        from truckgym.envs.vehicle.params import _SHAPES

        for name in _SHARED:
            if name in _SHAPES:
                _tuple(self, name, _SHAPES[name])
        for name, n in _VECTORS.items():
            if n:
                _tuple(self, name, n)
        check_fields_finite(self)
        check_positive(
            self,
            "track",
            "rear_track",
            "trailer_track",
            "frame_mass",
            "cab_mass",
            "trailer_body_mass",
            "trailer_axle_mass",
            "fifth_wheel_height",
            "payload_height",
            "wheel_mass",
        )
        name = type(self).__name__
        if not self.axle_x[0] > self.axle_x[1] > self.axle_x[2]:
            raise ValueError(f"{name}.axle_x must decrease front to rear, got {self.axle_x}")
        a = self.trailer_axle_x
        if not 0.0 > a[0] > a[1] > a[2]:
            raise ValueError(f"{name}.trailer_axle_x must be behind the kingpin, front to rear")
        lo, hi = PAYLOAD_RANGE
        if isinstance(self.payload_fraction, bool) or not lo <= self.payload_fraction <= hi:
            raise ValueError(
                f"{name}.payload_fraction must be in [{lo:g}, {hi:g}], got "
                f"{self.payload_fraction!r}"
            )
        if self.rated_payload_mass <= 0.0:
            raise ValueError(f"{name}: the design loads leave no payload for the trailer")
        if not self.axle_x[2] < self.fifth_wheel_x < self.axle_x[0]:
            raise ValueError(
                f"{name}: the design loads put the fifth wheel at x = {self.fifth_wheel_x:.2f} m,"
                " outside the tractor's wheelbase"
            )

    @classmethod
    def from_asset(
        cls, name: str = "vehicle/tractor_semitrailer.toml", **overrides
    ) -> ArticulatedParams:
        return from_asset(cls, name, **overrides)

    # ------------------------------------------------------------------ masses
    @property
    def wheel_radius_unloaded(self) -> float:
        return TruckParams.wheel_radius_unloaded.fget(self)  # [m] the same tire

    @property
    def tandem_x(self) -> float:
        return 0.5 * (self.axle_x[1] + self.axle_x[2])  # [m]

    @property
    def tandem_half_spread(self) -> float:
        return 0.5 * (self.axle_x[1] - self.axle_x[2])  # [m]

    @property
    def front_unsprung(self) -> float:
        return self.front_axle_mass + 2 * (self.knuckle_mass + self.wheel_mass)  # [kg]

    @property
    def rear_unsprung(self) -> float:
        return 2 * (self.rear_axle_mass + 4 * self.wheel_mass)  # [kg] two axles, dual tires

    @property
    def trailer_unsprung(self) -> float:
        return 3 * (self.trailer_axle_mass + 4 * self.wheel_mass)  # [kg] three axles, duals

    @property
    def tractor_curb(self) -> float:
        return self.frame_mass + self.cab_mass + self.front_unsprung + self.rear_unsprung

    @property
    def curb_mass(self) -> float:
        return self.tractor_curb + self.trailer_body_mass + self.trailer_unsprung  # [kg]

    @property
    def rated_payload_mass(self) -> float:
        d = self.design_loads
        kingpin = d[0] + d[1] - self.tractor_curb  # [kg] K / g at rated payload
        springs = d[2] - self.trailer_unsprung  # [kg] 3 S / g
        return kingpin + springs - self.trailer_body_mass

    @property
    def payload_mass(self) -> float:
        return self.payload_fraction * self.rated_payload_mass  # [kg]

    @property
    def payload_cg(self) -> tuple[float, float]:
        """[m] (x relative to the kingpin, z above ground) of the payload block: where the
        design loads put the rated payload."""
        d = self.design_loads
        s3 = d[2] - self.trailer_unsprung  # [kg] on the three axles' springs
        m_t = self.trailer_body_mass + self.rated_payload_mass  # [kg] trailer sprung
        x_t = s3 / 3.0 * sum(self.trailer_axle_x) / m_t  # [m] its CG from the kingpin
        x_p = (m_t * x_t - self.trailer_body_mass * self.trailer_body_cg[0]) / (
            self.rated_payload_mass
        )
        return x_p, self.payload_box[2] + 0.5 * self.payload_height

    def _trailer_statics(self) -> tuple[float, float]:
        """(kingpin, one axle's spring) loads [kg] at this payload."""
        m_b, m_p = self.trailer_body_mass, self.payload_mass
        x_p, _ = self.payload_cg
        m_t = m_b + m_p
        x_t = (m_b * self.trailer_body_cg[0] + m_p * x_p) / m_t
        s = m_t * x_t / sum(self.trailer_axle_x)  # [kg] moments about the kingpin
        return m_t - 3.0 * s, s

    @property
    def fifth_wheel_x(self) -> float:
        """[m] the coupling's x on the tractor: the steer axle gets its design load at rated
        payload (lever rule between the steer axle and the tandem centre)."""
        d = self.design_loads
        x_f, x_r = self.axle_x[0], self.tandem_x
        kingpin = d[0] + d[1] - self.tractor_curb  # [kg]
        front_sprung = d[0] - self.front_unsprung
        moment = (
            front_sprung * (x_f - x_r)
            - self.frame_mass * (self.frame_cg[0] - x_r)
            - (self.cab_mass * (self.cab_cg[0] - x_r))
        )
        return x_r + moment / kingpin

    @property
    def static_axle_loads(self) -> tuple[float, ...]:
        """[kg] steer, drive 1, drive 2, trailer 1-3 at this payload."""
        kingpin, spring = self._trailer_statics()
        x_f, x_r, x_k = self.axle_x[0], self.tandem_x, self.fifth_wheel_x
        moment = (
            self.frame_mass * (self.frame_cg[0] - x_r)
            + self.cab_mass * (self.cab_cg[0] - x_r)
            + kingpin * (x_k - x_r)
        )
        front = moment / (x_f - x_r) + self.front_unsprung
        tractor = self.frame_mass + self.cab_mass + kingpin + self.front_unsprung
        rear = 0.5 * (tractor - front) + 0.5 * self.rear_unsprung
        trailer = spring + self.trailer_unsprung / 3.0
        return (front, rear, rear, trailer, trailer, trailer)

    @property
    def gross_mass(self) -> float:
        return float(sum(self.static_axle_loads))  # [kg]

    @property
    def axle_positions(self) -> tuple[float, ...]:
        """[m] every axle's x in the tractor frame, articulation angle zero."""
        x_k = self.fifth_wheel_x
        return (*self.axle_x, *(x_k + a for a in self.trailer_axle_x))

    @property
    def axle_tracks(self) -> tuple[float, ...]:
        return (self.track, self.rear_track, self.rear_track, *(self.trailer_track,) * 3)

    #: tires per wheel position (a dual pair is one contact), per axle
    tires_per_wheel = (1, 2, 2, 2, 2, 2)

    @property
    def static_wheel_loads(self) -> np.ndarray:
        """[N] per wheel position, steer left/right, then each axle's left and right."""
        return np.repeat(np.array(self.static_axle_loads) * 0.5 * G, 2)

    def static_deflection(self, axle: int) -> float:
        """[m] of each tire of ``axle`` (a dual pair shares its load)."""
        load = 0.5 * self.static_axle_loads[axle] * G / self.tires_per_wheel[axle]
        return load / self.tire_vertical[0]

    def cg_height(self) -> float:
        """[m] of the whole combination at static equilibrium."""
        r0 = self.wheel_radius_unloaded
        _, zp = self.payload_cg
        parts = [
            (self.frame_mass, self.frame_cg[1]),
            (self.cab_mass, self.cab_cg[1]),
            (self.trailer_body_mass, self.trailer_body_cg[1]),
            (self.payload_mass, zp),
        ]
        for k, m in enumerate(
            (self.front_unsprung, *(self.rear_unsprung / 2,) * 2, *(self.trailer_unsprung / 3,) * 3)
        ):
            parts.append((m, r0 - self.static_deflection(k)))
        return sum(m * z for m, z in parts) / self.gross_mass

    def static_stability_factor(self) -> float:
        """T / (2 h) [g] of the trailer's track and the loaded trailer's CG height: the
        combination rolls over about its semitrailer first when it is laden."""
        r0 = self.wheel_radius_unloaded
        _, zp = self.payload_cg
        m_b, m_p, m_u = self.trailer_body_mass, self.payload_mass, self.trailer_unsprung
        z_u = r0 - self.static_deflection(3)
        h = (m_b * self.trailer_body_cg[1] + m_p * zp + m_u * z_u) / (m_b + m_p + m_u)
        return self.trailer_track / (2.0 * h)


__all__ = ["ArticulatedParams"]
