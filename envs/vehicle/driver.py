"""Driver models: a geometric path follower (steering) and a cruise speed controller.

Pure Python/numpy, plain floats per call (a few microseconds), parameters in
``assets/vehicle/driver.toml``. See ``docs/vehicle_driver.md`` for the derivations.

* :class:`PathFollower` - pure pursuit on the centre of the travel lane, referenced to the
  equivalent rear axle (the tandem centre of the 6x4 truck), look-ahead
  ``L_d = clip(L0 + t_la v, L_min, L_max)``, optional understeer feed-forward from the lane
  curvature. Geometric only: it steers along the lane and never changes the speed, so it cannot
  save a truck that enters a curve faster than its tires allow.
* :class:`RateLimiter` - a slew-rate limiter the vehicle applies to the steering command.
* :class:`SpeedController` - PI on the speed error (force-scaled, conditional integration
  anti-windup, optional gravity feed-forward) producing a longitudinal demand in [-1, 1] that
  :func:`blend` maps to throttle, retarder and service brake (retarder first).

Frames: world x east, y north, yaw counter-clockwise from +x [rad]; steering angle positive
to the left (counter-clockwise), like road curvature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from truckgym.envs.validation import scalar_in_range
from truckgym.envs.vehicle.driver_params import (
    DriverParams,
    G,
    default_params,
)

#: station step of the tabulated lane centre [m]; cubic Hermite interpolation between the
#: samples is within ~ds^4 / (384 R^3) of the lane (1e-11 m on R = 100 m)
_TABLE_STEP = 1.0
#: a projection that jumps farther than this [m] along the road, or ends farther than
#: _REINIT_OFFSET [m] from the lane, is redone from the road's global query
_REINIT_JUMP = 50.0
_REINIT_OFFSET = 15.0
#: speed floor [m/s] of the power-limited drive force P / v
_V_POWER_FLOOR = 1.0


def _finite(name: str, value) -> float:
    """``value`` as a finite float; the error names the argument (fast path: no call)."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        x = math.nan
    if x - x != 0.0:  # NaN or inf
        return scalar_in_range(name, value, -math.inf, math.inf, lo_open=True, hi_open=True)
    return x


# ----------------------------------------------------------------------------- steering
class RateLimiter:
    """Slew-rate (and optional range) limiter: the output moves towards the target by at most
    ``max_rate * dt`` per step. Used by the vehicle for the steering actuator."""

    __slots__ = ("hi", "lo", "max_rate", "value")

    def __init__(
        self,
        max_rate: float,
        *,
        lo: float = -math.inf,
        hi: float = math.inf,
        initial: float = 0.0,
    ) -> None:
        self.max_rate = scalar_in_range(
            "max_rate", max_rate, 0.0, math.inf, lo_open=True, hi_open=True
        )
        self.lo = float(lo)
        self.hi = float(hi)
        if not self.lo < self.hi:
            raise ValueError(f"lo must be < hi, got lo={lo!r}, hi={hi!r}")
        self.value = scalar_in_range("initial", initial, self.lo, self.hi)

    @classmethod
    def for_steering(cls, params: DriverParams | None = None, initial: float = 0.0):
        """Road-wheel steering actuator: rate ``max_steer_rate``, range ``±max_steer``."""
        p = default_params() if params is None else params
        return cls(p.max_steer_rate_rad, lo=-p.max_steer, hi=p.max_steer, initial=initial)

    def reset(self, value: float = 0.0) -> None:
        self.value = scalar_in_range("value", value, self.lo, self.hi)

    def step(self, target: float, dt: float) -> float:
        """Advance by ``dt`` [s] towards ``target``; return the new output."""
        target = _finite("target", target)
        dt = float(dt)
        if not dt > 0.0 or dt == math.inf:
            scalar_in_range("dt", dt, 0.0, math.inf, lo_open=True, hi_open=True)
        target = min(max(target, self.lo), self.hi)
        du = self.max_rate * dt
        v = self.value
        v = min(max(target, v - du), v + du)
        self.value = v
        return v


class PathFollower:
    """Pure-pursuit steering along the travel-lane centre of a :class:`~truckgym.envs.roads.Road`.

    Reference point: the equivalent rear axle, i.e. the centre of the rear tandem (KRAZ axles
    at 0, -4.08, -5.48 m: tandem centre 4.78 m behind the front axle = ``wheelbase``). Each
    call projects that point on the lane centre (station ``s``), takes the goal point on the
    lane at station ``s + L_d``, and steers on the circle through the goal point tangent to
    the heading: ``kappa = 2 y_G / (x_G^2 + y_G^2)`` (goal in vehicle axes),
    ``delta = atan(W kappa) + K_us v^2 kappa_lane(s + L_d / 3)``, clipped to ``±max_steer``.
    A kinematic vehicle on a circle is then exactly on the lane in steady state with
    ``delta = atan(W / R)``; on a clothoid of sharpness c it runs ``c L_d^3 / 6`` inside.

    ``offset`` is the tracked lateral offset [m, + left] (default: the travel-lane centre of
    the road's cross-section).
    """

    def __init__(self, road, params: DriverParams | None = None, *, offset: float | None = None):
        self.params = p = default_params() if params is None else params
        if not isinstance(p, DriverParams):
            raise ValueError(f"params must be DriverParams, got {type(p).__name__}")
        for attr in ("station_offset", "world_xy", "heading", "curvature", "length", "spec"):
            if not hasattr(road, attr):
                raise ValueError(f"road must be a truckgym Road (no {attr!r}), got {road!r}")
        self.road = road
        d = road.spec.cross_section.lane_centre if offset is None else offset
        self.offset = scalar_in_range("offset", d, -50.0, 50.0)  # [m]
        length = float(road.length)
        n = max(2, math.ceil(length / _TABLE_STEP) + 1)
        st = np.linspace(0.0, length, n)
        x, y = road.world_xy(st, self.offset)
        hd = np.asarray(road.heading(st), dtype=float)
        k = np.asarray(road.curvature(st), dtype=float)
        self._ds = length / (n - 1)
        self._inv_ds = 1.0 / self._ds
        self._n = n
        self._length = length
        # plain lists: indexing them with ints is the cheapest gather Python has
        self._x, self._y = x.tolist(), y.tolist()
        self._c, self._s = np.cos(hd).tolist(), np.sin(hd).tolist()
        self._k_lane = (k / (1.0 - k * self.offset)).tolist()  # lane-centre curvature [1/m]
        self._m = ((1.0 - k * self.offset) * self._ds).tolist()  # lane length per sample [m]
        self._W = p.wheelbase
        self._L0, self._Lt = p.lookahead_base, p.lookahead_time
        self._Lmin, self._Lmax = p.lookahead_min, p.lookahead_max
        self._dmax = p.max_steer
        self._kus = p.understeer_rad
        self.reset()

    # ----------------------------------------------------------------- state
    def reset(self) -> None:
        """Forget the tracked station (next call projects from scratch)."""
        self.station: float | None = None  # [m] station of the reference point
        self.lateral_error = 0.0  # [m] reference point from the lane centre, + left
        self.heading_error = 0.0  # [rad] yaw minus lane heading, wrapped to (-pi, pi]
        self.lookahead_distance = 0.0  # [m] of the last call
        self.unclipped_steer = 0.0  # [rad] before the ±max_steer clip

    def lookahead(self, speed: float) -> float:
        """Look-ahead distance L_d = clip(L0 + t_la max(v, 0), L_min, L_max) [m]."""
        v = _finite("speed", speed)
        return min(max(self._L0 + self._Lt * max(v, 0.0), self._Lmin), self._Lmax)

    def _lane(self, s: float):
        """Lane point (x, y), unit tangent (c, s) and lane curvature at station s; the road
        continues straight before 0 and past its end."""
        u = s * self._inv_ds
        if u <= 0.0:
            c, sn = self._c[0], self._s[0]
            return self._x[0] + s * c, self._y[0] + s * sn, c, sn, 0.0
        last = self._n - 1
        if u >= last:
            c, sn = self._c[last], self._s[last]
            e = s - self._length
            return self._x[last] + e * c, self._y[last] + e * sn, c, sn, 0.0
        i = int(u)
        f = u - i
        j = i + 1
        xs, ys, cs, ss, ks, ms = self._x, self._y, self._c, self._s, self._k_lane, self._m
        # cubic Hermite in position (the tangent dP/ds = (1 - k d) T is known at the samples:
        # exact to O(ds^4) on arcs), linear in the tangent and the curvature
        f2 = f * f
        f3 = f2 * f
        h01 = 3.0 * f2 - 2.0 * f3
        h00 = 1.0 - h01
        h10 = (f3 - 2.0 * f2 + f) * ms[i]
        h11 = (f3 - f2) * ms[j]
        ci, si, cj, sj = cs[i], ss[i], cs[j], ss[j]
        return (
            h00 * xs[i] + h01 * xs[j] + h10 * ci + h11 * cj,
            h00 * ys[i] + h01 * ys[j] + h10 * si + h11 * sj,
            ci + f * (cj - ci),
            si + f * (sj - si),
            ks[i] + f * (ks[j] - ks[i]),
        )

    def _project(self, x: float, y: float, s: float):
        """Two Newton steps of the foot point on the lane centre from station ``s``; returns
        (station [m], offset from the lane centre [m, + left])."""
        n = 0.0
        d = self.offset
        for _ in range(2):
            px, py, c, sn, kl = self._lane(s)
            dx, dy = x - px, y - py
            t = dx * c + dy * sn
            n = dy * c - dx * sn
            # foot point on the lane's osculating circle: lane arc length t / (1 - kl n); one
            # metre of lane is 1 / (1 + kl d) metres of station (kl = k / (1 - k d))
            den = 1.0 - kl * n
            s += t * (1.0 + kl * d) / den if den > 0.1 else t
        return s, n

    # ----------------------------------------------------------------- control
    def steer(self, x: float, y: float, yaw: float, speed: float) -> float:
        """Front road-wheel steering command [rad, + left] for the reference point (x, y) [m]
        (equivalent rear axle), ``yaw`` [rad] and ``speed`` [m/s] (look-ahead uses max(v, 0))."""
        x = _finite("x", x)
        y = _finite("y", y)
        yaw = _finite("yaw", yaw)
        v = _finite("speed", speed)
        s = self.station
        if s is None:
            s = self._global_station(x, y)
        s_new, n = self._project(x, y, s)
        if abs(s_new - s) > _REINIT_JUMP or abs(n) > _REINIT_OFFSET:
            s_new, n = self._project(x, y, self._global_station(x, y))
        s = s_new
        self.station = s
        self.lateral_error = n
        ch, sh = math.cos(yaw), math.sin(yaw)
        _, _, c, sn, _ = self._lane(s)
        self.heading_error = math.atan2(sh * c - ch * sn, ch * c + sh * sn)
        L = min(max(self._L0 + self._Lt * max(v, 0.0), self._Lmin), self._Lmax)
        self.lookahead_distance = L
        gx, gy, _, _, _ = self._lane(s + L)
        dx, dy = gx - x, gy - y
        xl = dx * ch + dy * sh  # goal point in vehicle axes [m]
        yl = dy * ch - dx * sh
        r2 = xl * xl + yl * yl  # ~L^2 >= L_min^2 for a point projected at station s
        kappa = 2.0 * yl / r2 if r2 > 1e-6 else 0.0  # [1/m] arc through the goal point
        delta = math.atan(self._W * kappa)
        if self._kus != 0.0:
            delta += self._kus * v * v * self._lane(s + L / 3.0)[4]
        self.unclipped_steer = delta
        dmax = self._dmax
        return dmax if delta > dmax else (-dmax if delta < -dmax else delta)

    def _global_station(self, x: float, y: float) -> float:
        s, _ = self.road.station_offset(x, y)
        return float(s)


# ----------------------------------------------------------------------------- speed
@dataclass(frozen=True, slots=True)
class LongitudinalCommand:
    """Pedal commands, each in [0, 1]; ``demand`` in [-1, 1] is what they were blended from."""

    throttle: float
    retarder: float
    brake: float
    demand: float


def blend(demand: float, retarder_share: float) -> LongitudinalCommand:
    """Map a longitudinal demand in [-1, 1] to pedals. ``demand >= 0``: throttle = demand.
    ``demand`` in [-r, 0): retarder = -demand / r, no brake. ``demand < -r``: retarder = 1,
    brake = (-demand - r) / (1 - r). With r = F_ret / (F_ret + F_brake) the retarding force is
    linear in the demand and the service brake is used only once the retarder is saturated."""
    u = scalar_in_range("demand", demand, -1.0, 1.0)
    r = scalar_in_range("retarder_share", retarder_share, 0.0, 1.0, hi_open=True)
    if u >= 0.0:
        return LongitudinalCommand(u, 0.0, 0.0, u)
    a = -u
    if a <= r:
        return LongitudinalCommand(0.0, a / r, 0.0, u)
    return LongitudinalCommand(0.0, 1.0 if r > 0.0 else 0.0, (a - r) / (1.0 - r), u)


class SpeedController:
    """Cruise control: target speed -> throttle / retarder / service brake.

    Two-degree-of-freedom, force-scaled PI in acceleration units. A reference speed v_r
    slews towards the target at ``target_rate`` (the driver's comfortable acceleration);
    then::

        e = v_r - v,   a_cmd = dv_r/dt + kp e + I,   dI/dt = ki e
        F = m a_cmd + g_ff m g sin(theta),  sin(theta) = grade / sqrt(1 + grade^2)

    F is clipped to [-(F_ret + F_brake), F_drive(v)] with F_drive(v) = min(F_max, P / v), then
    scaled to the demand (by F_drive for F > 0, by F_ret + F_brake for F < 0) and blended
    (:func:`blend`). Anti-windup: while F is saturated in the direction of the error the
    integrator holds, and the reference moves no faster than the force the feedback leaves
    free allows and leads the speed by at most ``target_rate / kp`` (it never runs away from a
    truck that cannot follow; it may lag a truck that is too fast, which then brakes firmly).
    With
    kp = 2 zeta omega, ki = omega^2 the linear loop on a point mass is s^2 + kp s + ki (docs:
    omega = 0.2 rad/s, zeta = 1); the ramp reference with its acceleration feed-forward keeps
    the PI zero from overshooting target steps.
    """

    def __init__(self, params: DriverParams | None = None):
        self.params = p = default_params() if params is None else params
        if not isinstance(p, DriverParams):
            raise ValueError(f"params must be DriverParams, got {type(p).__name__}")
        self._m = p.mass
        self._kp, self._ki, self._rate = p.speed_kp, p.speed_ki, p.target_rate
        self._lead = p.target_rate / p.speed_kp  # [m/s] largest lead of the reference
        self._gff = p.grade_feedforward * p.mass * G
        self.reset()

    def reset(self, integral: float = 0.0, reference: float | None = None) -> None:
        """Clear the state: integrator ``integral`` [m/s^2] (e.g. the steady-state value) and
        reference speed [m/s] (``None``: start from the speed of the next call)."""
        self.integral = _finite("integral", integral)  # [m/s^2]
        self.reference = None if reference is None else _finite("reference", reference)
        self.force = 0.0  # [N] last (clipped) force command

    def drive_capacity(self, speed: float) -> float:
        """Tractive force the design model has at full throttle [N]: min(F_max, P / v)."""
        p = self.params
        return min(p.drive_force_max, p.drive_power_max / max(speed, _V_POWER_FLOOR))

    def control(
        self,
        target_speed: float,
        speed: float,
        dt: float,
        grade: float = 0.0,
        *,
        drive_capacity: float | None = None,
        retarder_capacity: float | None = None,
        brake_capacity: float | None = None,
    ) -> LongitudinalCommand:
        """One control step of ``dt`` [s]: ``target_speed`` and ``speed`` [m/s], road
        ``grade`` dz/ds [-] (negative downhill). The capacities [N] override the design model's
        (e.g. the driveline's retarder force at the current speed and gear)."""
        vt = _finite("target_speed", target_speed)
        if vt < 0.0:
            scalar_in_range("target_speed", vt, 0.0)
        v = _finite("speed", speed)
        dt = _finite("dt", dt)
        if not dt > 0.0:
            scalar_in_range("dt", dt, 0.0, lo_open=True)
        gr = _finite("grade", grade)
        if abs(gr) > 1.0:
            scalar_in_range("grade", gr, -1.0, 1.0)
        p = self.params
        f_hi = (
            self.drive_capacity(v)
            if drive_capacity is None
            else self._cap("drive_capacity", drive_capacity, positive=True)
        )
        f_ret = (
            p.retarder_force_max
            if retarder_capacity is None
            else self._cap("retarder_capacity", retarder_capacity)
        )
        f_brk = (
            p.brake_force_max
            if brake_capacity is None
            else self._cap("brake_capacity", brake_capacity, positive=True)
        )
        f_lo = -(f_ret + f_brk)
        m = self._m
        f_ff = self._gff * gr / math.sqrt(1.0 + gr * gr)
        kp, ki = self._kp, self._ki
        i_old = self.integral
        # reference speed: slews towards the target at <= target_rate, and no faster than the
        # force left over by the feedback allows (it never runs away from the truck)
        vr_old = v if self.reference is None else self.reference
        a_fb = kp * (vr_old - v) + i_old
        a_ref = min(max((vt - vr_old) / dt, -self._rate), self._rate)
        if a_ref > 0.0:
            a_ref = min(a_ref, max((f_hi - f_ff) / m - a_fb, 0.0))
        elif a_ref < 0.0:
            a_ref = max(a_ref, min((f_lo - f_ff) / m - a_fb, 0.0))
        vr = vr_old + a_ref * dt
        if (a_ref > 0.0 and vr > vt) or (a_ref < 0.0 and vr < vt):
            vr = vt  # rounding: land on the target
        if vr > v + self._lead:
            # a truck that fell behind (a hill at full throttle) is caught up by a new ramp
            # from its own speed, never by the P term alone: it may lead by rate / kp only
            vr, a_ref = v + self._lead, 0.0
        e = vr - v
        i_new = i_old + ki * e * dt
        f = m * (a_ref + kp * e + i_new) + f_ff
        if (f > f_hi and e > 0.0) or (f < f_lo and e < 0.0):
            i_new = i_old  # conditional integration: saturated in the direction of the error
            f = m * (a_ref + kp * e + i_new) + f_ff
        self.reference = vr
        self.integral = i_new
        f = min(max(f, f_lo), f_hi)
        self.force = f
        demand = f / f_hi if f >= 0.0 else f / -f_lo
        return blend(demand, f_ret / (f_ret + f_brk))

    @staticmethod
    def _cap(name: str, value, positive: bool = False) -> float:
        x = _finite(name, value)
        if x < 0.0 or (positive and x == 0.0):
            scalar_in_range(name, x, 0.0, lo_open=positive)
        return x
