"""Truck driveline: diesel engine maps, 12-speed AMT with automatic shifting, tandem drive axle
and the vehicle's endurance brake (a hydrodynamic retarder, an exhaust brake or none;
:mod:`truckgym.envs.vehicle.endurance`). Pure Python floats: :meth:`Driveline.step` runs once per
physics step (100-240 Hz) and costs a few microseconds.

Model (docs/vehicle_driveline.md has the equations, values and validation numbers):

* engine torque T_e(n, u) = T_mot(n) + u (T_full(n) - T_mot(n)), throttle u in [0, 1], the two
  curves linearly interpolated in a table and held constant outside it (T_full is 0 at the
  2200 rpm governor, so the engine cannot drive above it);
* the engine is rigidly coupled to the driven wheels through gear ratio i_g and final drive i_0
  when the clutch is closed: n = omega_w i_g i_0 (omega_w the mean driven-wheel spin). The wheel
  torque is T_e i_g i_0 eta_g eta_0 / n_driven when the engine drives and T_e i_g i_0 /
  (eta_g eta_0) / n_driven when the wheels drive the engine (the gear losses then add to the
  braking), so the losses always take power out;
* clutch: below ``launch_speed`` the clutch slips: the engine runs at max(n_kin, idle + u
  (launch - idle)) and passes u T_full(n) to the wheels (the AMT clutch controller transmits
  what the driver asks for); at u = 0 it is open (no creep, no engine braking). While slipping
  or open the engine inertia is not seen by the wheels;
* shifting: upshift above ``upshift_speed``, downshift below ``downshift_speed`` (kinematic
  engine speed from the vehicle speed, as a TCU reads the output shaft / vehicle speed signal,
  so that wheel spin does not trigger shifts); a shift opens the clutch for ``shift_time``
  (no engine torque, engine inertia decoupled), shifts are ``min_shift_interval`` apart and a
  reversal (down after up or up after down) waits ``reversal_delay``. The parameter check
  requires every upshift to land above the downshift speed, so a steady speed cannot hunt;
* hold gear / engine brake: when retarding is demanded (``hold_gear`` or throttle 0 with the
  retarder on) there is no upshift unless the engine exceeds ``overspeed_limit``, and the
  gearbox downshifts (skipping gears if needed) to keep the engine between
  ``engine_brake_min_speed`` and ``engine_brake_max_speed``: the long-downgrade driver's low
  gear;
* one-gear-down request (``downshift``, a level: it acts while it is given): it engages the
  hold-gear mode and, when that mode itself keeps the gear, shifts one gear down provided no
  shift is in progress, ``min_shift_interval`` (and after an upshift ``reversal_delay``) has
  passed and the lower gear's kinematic engine speed is at or below ``overspeed_limit``;
  otherwise the gear stays. Held, it takes one more gear every ``min_shift_interval`` until the
  next gear would overspeed the engine (a gear taken near the limit is given back by the
  overspeed upshift if the truck then gains speed);
* endurance brake, commanded by one lever in [0, 1]. A retarder on the prop shaft (after the
  gearbox, so it keeps braking during shifts): T_r = f min(T_max, T_max (omega_p /
  omega_knee)^2, P_max / omega_p), omega_p = omega_w i_0, f the chamber fill following the
  lever with a first-order lag. An exhaust brake: on above the lever's threshold, its table
  torque added to the motoring drag at the flywheel (clutch closed, throttle 0), the valve's
  effect following with a first-order lag. Their power leaves by the retarder oil or the
  exhaust, never the brakes. No thermal derate is modelled: real retarders cut torque when the
  coolant overheats (see docs).

Sign conventions: torques at the wheels are positive when driving the truck forward; engine
braking and retarder torques are negative. Speeds in rad/s unless a name says rpm.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from typing import NamedTuple

from truckgym.envs.validation import scalar_in_range
from truckgym.envs.vehicle.driveline_params import DrivelineParams
from truckgym.envs.vehicle.endurance import EnduranceBrake, RetarderParams

__all__ = ["RPM", "Driveline", "DrivelineParams", "DrivelineState"]

#: rad/s per rpm (unit conversion).
RPM = math.pi / 30.0


class DrivelineState(NamedTuple):
    """Output of one :meth:`Driveline.step` (a NamedTuple: cheap to build every step)."""

    wheel_torque: float  #: [N m] per driven wheel: engine + endurance brake (> 0 drives)
    engine_speed: float  #: [rad/s]
    engine_torque: float  #: [N m] at the flywheel (clutch torque while slipping)
    gear: int  #: engaged (or, while shifting, target) gear, 1 = lowest
    retarder_torque: float  #: [N m] prop-shaft retarder share of wheel_torque per wheel (<= 0)
    retarder_power: float  #: [W] absorbed by the endurance brake (>= 0): oil or exhaust heat
    engine_power: float  #: [W] at the flywheel (< 0 when engine braking)
    shifting: bool  #: clutch open for a gear change
    clutch_slipping: bool  #: launch / low-speed clutch slip or open
    reflected_inertia: float  #: [kg m^2] driveline inertia seen at each driven wheel


def _interp(x: float, xs: tuple[float, ...], ys: tuple[float, ...]) -> float:
    """Piecewise-linear table lookup held constant outside the table (plain floats: fast)."""
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    i = bisect_right(xs, x)
    x0 = xs[i - 1]
    y0 = ys[i - 1]
    return y0 + (ys[i] - y0) * (x - x0) / (xs[i] - x0)


def _interp2(x: float, xs: tuple[float, ...], ya: tuple[float, ...], yb: tuple[float, ...]):
    """:func:`_interp` of two tables over the same ``xs`` at one ``x`` (one search)."""
    if x <= xs[0]:
        return ya[0], yb[0]
    if x >= xs[-1]:
        return ya[-1], yb[-1]
    i = bisect_right(xs, x)
    x0 = xs[i - 1]
    a0 = ya[i - 1]
    b0 = yb[i - 1]
    return a0 + (ya[i] - a0) * (x - x0) / (xs[i] - x0), b0 + (yb[i] - b0) * (x - x0) / (xs[i] - x0)


_new_tuple = tuple.__new__
#: the order in which Driveline.step builds a DrivelineState
_STATE_FIELDS = (
    "wheel_torque",
    "engine_speed",
    "engine_torque",
    "gear",
    "retarder_torque",
    "retarder_power",
    "engine_power",
    "shifting",
    "clutch_slipping",
    "reflected_inertia",
)
if DrivelineState._fields != _STATE_FIELDS:
    raise ImportError("Driveline.step builds DrivelineState in another order than its fields")


def _bad(name: str, value, lo: float, hi: float, **kw) -> None:
    scalar_in_range(name, value, lo, hi, **kw)  # raises with the interval in the message
    raise ValueError(f"{name} is out of range: {value!r}")  # pragma: no cover


class Driveline:
    """Engine + AMT + drive axle + endurance brake, stepped once per physics step.

    ``endurance``: the endurance brake's parameters (:class:`RetarderParams`,
    :class:`ExhaustBrakeParams`) or ``None`` for none; by default the hydrodynamic retarder of
    the default vehicle (``endurance/hydrodynamic_retarder.toml``)."""

    def __init__(
        self,
        params: DrivelineParams | None = None,
        wheel_radius: float | None = None,
        endurance: EnduranceBrake | str | None = "default",
    ):
        self.params = DrivelineParams.from_asset() if params is None else params
        if isinstance(endurance, str):
            if endurance != "default":
                raise ValueError(f"endurance must be brake parameters or None, got {endurance!r}")
            endurance = RetarderParams.from_asset()
        self.endurance = endurance
        self._ret = endurance if endurance is not None and endurance.kind == "retarder" else None
        self._exh = endurance if endurance is not None and endurance.kind == "exhaust" else None
        # [s] the endurance brake's lag (None: no endurance brake)
        lagged = self._ret if self._ret is not None else self._exh
        self._tau = None if lagged is None else lagged.time_constant
        if wheel_radius is None:
            from truckgym.envs.tires import WheelParams

            wheel_radius = WheelParams.from_asset().radius
        #: rolling radius used to turn vehicle speed into a shaft speed for the schedule [m]
        self.wheel_radius = scalar_in_range("wheel_radius", wheel_radius, 0.0, 2.0, lo_open=True)
        p = self.params
        # Everything in rad/s and plain floats once, so that step() does no conversions.
        self._w_pts = tuple(x * RPM for x in p.engine_speed_points)
        self._t_full = p.full_load_torque
        self._t_mot = p.motoring_torque
        self._i0 = p.final_drive_ratio
        self._eta0 = p.final_drive_efficiency
        self._ratios = tuple(g * p.final_drive_ratio for g in p.gear_ratios)  # overall i_g i_0
        self._eta = tuple(e * p.final_drive_efficiency for e in p.gear_efficiencies)
        self._n = float(p.driven_wheels)
        self._w_idle = p.idle_speed * RPM
        self._w_launch = p.launch_speed * RPM
        self._w_up = p.upshift_speed * RPM
        self._w_down = p.downshift_speed * RPM
        self._w_mid = 0.5 * (p.upshift_speed + p.downshift_speed) * RPM
        self._w_over = p.overspeed_limit * RPM
        self._w_eb_min = p.engine_brake_min_speed * RPM
        self._w_eb_max = p.engine_brake_max_speed * RPM
        self._w_knee = self._ret.knee_speed * RPM if self._ret is not None else 1.0
        self._j_prop = p.prop_shaft_inertia * p.final_drive_ratio**2 / self._n  # [kg m^2]
        self._j_locked = tuple(
            (p.engine_inertia * r * r + p.prop_shaft_inertia * p.final_drive_ratio**2) / self._n
            for r in self._ratios
        )
        self.reset()

    # ---------------------------------------------------------------- static characteristics
    def full_load_torque(self, engine_speed: float) -> float:
        """Full-load torque at ``engine_speed`` [rad/s] -> [N m]."""
        return _interp(engine_speed, self._w_pts, self._t_full)

    def motoring_torque(self, engine_speed: float) -> float:
        """Motoring (engine-brake) torque at ``engine_speed`` [rad/s] -> [N m] (<= 0)."""
        return _interp(engine_speed, self._w_pts, self._t_mot)

    def engine_torque(self, engine_speed: float, throttle: float) -> float:
        """Flywheel torque at ``engine_speed`` [rad/s], throttle in [0, 1] -> [N m]."""
        if not 0.0 <= throttle <= 1.0:
            _bad("throttle", throttle, 0.0, 1.0)
        t_mot = _interp(engine_speed, self._w_pts, self._t_mot)
        return t_mot + throttle * (_interp(engine_speed, self._w_pts, self._t_full) - t_mot)

    def retarder_shaft_torque(self, shaft_speed: float, level: float = 1.0) -> float:
        """Steady retarder braking torque at the prop shaft [N m] (>= 0) at fill ``level``.

        T = level * min(T_max, T_max (omega / omega_knee)^2, P_max / omega); 0 at or below
        zero shaft speed [rad/s] (the retarder only brakes forward rotation here), and 0 for a
        vehicle without a hydrodynamic retarder.
        """
        if not 0.0 <= level <= 1.0:
            _bad("level", level, 0.0, 1.0)
        if not math.isfinite(shaft_speed):
            _bad("shaft_speed", shaft_speed, -math.inf, math.inf)
        if self._ret is None:
            return 0.0
        return self._ret.shaft_torque(shaft_speed, level)

    def exhaust_brake_torque(self, engine_speed: float, level: float = 1.0) -> float:
        """Steady exhaust-brake torque at the flywheel [N m] (>= 0) for lever ``level`` (on
        above the threshold) at ``engine_speed`` [rad/s]; 0 without an exhaust brake."""
        if not 0.0 <= level <= 1.0:
            _bad("level", level, 0.0, 1.0)
        e = self._exh
        if e is None or level <= e.on_threshold:
            return 0.0
        return e.engine_torque(engine_speed)

    def overall_ratio(self, gear: int) -> float:
        """i_g i_0 of ``gear`` (1-based) [-]."""
        return self._ratios[self._check_gear(gear) - 1]

    def max_retarding_force(
        self, vehicle_speed: float, retarder: float = 0.0, *, low_gear: bool = False
    ) -> tuple[float, int]:
        """Steady retarding force at the tire contacts [N] (>= 0) and the gear it uses.

        The long-downgrade driver's choice: the lowest gear whose engine speed stays at or
        below ``engine_brake_max_speed`` (the gear the engine-brake mode settles in: the most
        engine braking it seeks; the top gear if every gear would exceed it), clutch closed,
        throttle 0, plus the endurance brake at lever ``retarder`` (retarder fill, or the
        exhaust brake on above its threshold). ``low_gear``: the lowest gear at or below
        ``overspeed_limit`` instead, where the descent action's held "down" request settles
        (the step's one-gear-down rule). No clutch (and so no engine braking) below
        ``launch_speed``. The basis of ``descent.safe_descent_speed``.
        """
        v = scalar_in_range("vehicle_speed", vehicle_speed, 0.0, 60.0)
        level = scalar_in_range("retarder", retarder, 0.0, 1.0)
        if not isinstance(low_gear, bool):
            raise ValueError(f"low_gear must be True or False, got {low_gear!r}")
        w_cap = self._w_over if low_gear else self._w_eb_max  # [rad/s]
        w_wheel = v / self.wheel_radius  # [rad/s]
        gear = len(self._ratios)
        for k, r in enumerate(self._ratios):
            if w_wheel * r <= w_cap:
                gear = k + 1
                break
        r = self._ratios[gear - 1]
        w_e = w_wheel * r
        t_wheel = 0.0  # [N m] summed over the driven wheels, braking > 0
        if w_e >= self._w_launch:
            t_eng = _interp(w_e, self._w_pts, self._t_mot) - self.exhaust_brake_torque(w_e, level)
            t_wheel = -t_eng * r / self._eta[gear - 1]
        t_wheel += self.retarder_shaft_torque(w_wheel * self._i0, level) * self._i0 / self._eta0
        return t_wheel / self.wheel_radius, gear

    # ----------------------------------------------------------------------------- state
    def reset(self, vehicle_speed: float = 0.0, gear: int | None = None) -> None:
        """Start at ``vehicle_speed`` [m/s] in ``gear`` (default: the schedule's gear)."""
        v = scalar_in_range("vehicle_speed", vehicle_speed, 0.0, 60.0)
        self._gear = (
            self._schedule_gear(v / self.wheel_radius) if gear is None else (self._check_gear(gear))
        )
        self._shift_left = 0.0  # [s] remaining clutch-open time of the current shift
        self._since_shift = math.inf  # [s] since the last shift started
        self._last_dir = 0  # +1 last shift was up, -1 down
        self._fill = 0.0  # retarder chamber fill or exhaust-valve effect [-]
        self._state = None
        self._lag_dt = None  # the dt of _lag_k, endurance.lag's factor 1 - exp(-dt / tau)
        self._lag_k = 0.0

    @property
    def gear(self) -> int:
        return self._gear

    @property
    def shifting(self) -> bool:
        return self._shift_left > 0.0

    def reflected_inertia(self) -> float:
        """Driveline inertia seen at each driven wheel now [kg m^2].

        Clutch closed: (J_e (i_g i_0)^2 + J_p i_0^2) / n_driven; clutch open or slipping (shift,
        launch): J_p i_0^2 / n_driven. Add it to each driven wheel's spin inertia.
        """
        s = self._state
        if s is None:
            return self._j_locked[self._gear - 1]
        return s.reflected_inertia

    def _check_gear(self, gear) -> int:
        if isinstance(gear, bool) or int(gear) != gear or not 1 <= gear <= len(self._ratios):
            raise ValueError(f"gear must be an integer in [1, {len(self._ratios)}], got {gear!r}")
        return int(gear)

    def _schedule_gear(self, w_wheel: float) -> int:
        """Gear for a standing start / reset: engine near mid-band, below the upshift speed."""
        r = self._ratios
        g = len(r)
        while g > 1 and w_wheel * r[g - 1] < self._w_mid and w_wheel * r[g - 2] < self._w_up:
            g -= 1
        return g

    def _target_gear(self, w_wheel: float, retarding: bool) -> tuple[int, bool]:
        """Gear the schedule wants now, and whether the shift is an emergency."""
        r = self._ratios
        g = self._gear
        w = w_wheel * r[g - 1]  # kinematic engine speed in the current gear [rad/s]
        top = len(r)
        if w > self._w_over and g < top:
            return g + 1, True  # protect the engine even when holding a gear
        if retarding:
            if w < self._w_eb_min:
                t = g
                while (
                    t > 1
                    and w_wheel * r[t - 1] < self._w_eb_min
                    and (w_wheel * r[t - 2] <= self._w_eb_max)
                ):
                    t -= 1
                return t, w < self._w_idle
            return g, False
        if w > self._w_up and g < top:
            return g + 1, False
        if w < self._w_down and g > 1:
            t = g
            while t > 1 and w_wheel * r[t - 1] < self._w_mid and w_wheel * r[t - 2] < self._w_up:
                t -= 1
            return t, w < self._w_idle
        return g, False

    def step(
        self,
        dt: float,
        throttle: float,
        retarder: float,
        wheel_omega: float,
        vehicle_speed: float,
        hold_gear: bool = False,
        *,
        downshift: bool = False,
    ) -> DrivelineState:
        """Advance the shift logic and retarder by ``dt`` [s]; torques for this step.

        ``wheel_omega`` [rad/s] is the mean spin of the driven wheels (sets the engine speed
        when the clutch is closed and the retarder speed); ``vehicle_speed`` [m/s] drives the
        shift schedule. ``hold_gear``: the hold-gear / engine-brake mode; ``downshift``: that
        mode plus one gear down where the engine speed allows it (a level request: one gear per
        ``min_shift_interval`` while given, never above ``overspeed_limit``; the module
        docstring). Returns :class:`DrivelineState` (torques per driven wheel).
        """
        # Cheap inline checks (NaN fails every comparison); the helper only builds the message.
        if not 0.0 < dt <= 1.0:
            _bad("dt", dt, 0.0, 1.0, lo_open=True)
        if not 0.0 <= throttle <= 1.0:
            _bad("throttle", throttle, 0.0, 1.0)
        if not 0.0 <= retarder <= 1.0:
            _bad("retarder", retarder, 0.0, 1.0)
        if not -1000.0 <= wheel_omega <= 1000.0:
            _bad("wheel_omega", wheel_omega, -1000.0, 1000.0)
        if not -60.0 <= vehicle_speed <= 60.0:
            _bad("vehicle_speed", vehicle_speed, -60.0, 60.0)
        p = self.params

        # Endurance brake: retarder chamber fill (proportional) or exhaust valve (on/off),
        # exact first-order update (dt-independent): endurance.lag, its factor kept for the dt
        ret, exh = self._ret, self._exh
        tau = self._tau
        if tau is not None:
            on = retarder if exh is None else (1.0 if retarder > exh.on_threshold else 0.0)
            if tau <= 0.0:
                fill = on
            else:
                if dt != self._lag_dt:
                    self._lag_k = 1.0 - math.exp(-dt / tau)
                    self._lag_dt = dt
                fill = self._fill + (on - self._fill) * self._lag_k
            self._fill = fill
        else:
            fill = 0.0

        # Shift schedule (only when no shift is in progress).
        self._since_shift += dt
        if self._shift_left <= 0.0:
            retarding = hold_gear or downshift or (throttle == 0.0 and retarder > 0.0)
            w_ref = max(vehicle_speed, 0.0) / self.wheel_radius
            target, emergency = self._target_gear(w_ref, retarding)
            g = self._gear
            if downshift and target == g > 1 and w_ref * self._ratios[g - 2] <= self._w_over:
                target = g - 1  # the requested gear down: the engine can take it
            if target != self._gear and self._since_shift >= p.min_shift_interval:
                direction = 1 if target > self._gear else -1
                if (
                    emergency
                    or direction == self._last_dir
                    or self._last_dir == 0
                    or self._since_shift >= p.reversal_delay
                ):
                    self._gear = target
                    self._shift_left = p.shift_time
                    self._since_shift = 0.0
                    self._last_dir = direction

        g = self._gear
        ratio = self._ratios[g - 1]
        w_kin = wheel_omega * ratio  # [rad/s] engine speed if the clutch were closed
        slipping = False
        p_exh = 0.0  # [W] exhaust-brake power
        if self._shift_left > 0.0:
            # Clutch open: the engine is being synchronised to the new gear; no torque passes.
            self._shift_left -= dt
            shifting = True
            w_e = max(w_kin, self._w_idle)
            t_e = 0.0
            t_wheel = 0.0
            j_refl = self._j_prop
        elif w_kin < self._w_launch:
            # Launch / crawl: the clutch slips and passes the torque the throttle asks for.
            shifting = False
            slipping = True
            w_e = max(w_kin, self._w_idle + throttle * (self._w_launch - self._w_idle))
            t_e = throttle * _interp(w_e, self._w_pts, self._t_full)
            t_wheel = t_e * ratio * self._eta[g - 1] / self._n
            j_refl = self._j_prop
        else:
            shifting = False
            w_e = w_kin
            t_mot, t_full = _interp2(w_e, self._w_pts, self._t_mot, self._t_full)
            t_e = t_mot + throttle * (t_full - t_mot)
            if exh is not None and fill > 0.0 and throttle == 0.0:
                # the valve raises the pumping loss; an opened accelerator releases it
                t_x = fill * exh.engine_torque(w_e)  # [N m] at the flywheel
                t_e -= t_x
                p_exh = t_x * w_e
            eta = self._eta[g - 1]
            # Losses always take power out: multiply when driving, divide when overrunning.
            t_wheel = t_e * ratio * (eta if t_e >= 0.0 else 1.0 / eta) / self._n
            j_refl = self._j_locked[g - 1]

        # Secondary retarder on the prop shaft (after the gearbox: works while shifting).
        w_p = wheel_omega * self._i0  # [rad/s]
        t_ret = 0.0
        p_ret = p_exh
        if ret is not None and fill > 0.0 and w_p > 0.0:
            x = w_p / self._w_knee
            t_sh = min(ret.max_torque, ret.max_torque * x * x)
            if ret.max_power < t_sh * w_p:
                t_sh = ret.max_power / w_p
            t_sh *= fill
            p_ret = t_sh * w_p
            t_ret = -t_sh * self._i0 / self._eta0 / self._n

        # DrivelineState's fields in order (_STATE_FIELDS), without its Python-level __new__
        state = _new_tuple(
            DrivelineState,
            (t_wheel + t_ret, w_e, t_e, g, t_ret, p_ret, t_e * w_e, shifting, slipping, j_refl),
        )
        self._state = state
        return state
