"""The emergency stop inside a :class:`~truckgym.envs.truck_env.TruckEnv` episode.

:class:`EnvEmergencyStop` is a base of ``TruckEnv``: where the ``emergency_stop_at`` option
brakes on a road (:meth:`~EnvEmergencyStop._resolve_stop`; in a share of the episodes with
``emergency_stop_probability``, :meth:`~EnvEmergencyStop._draw_stop`), the stop run from the
env's current state with its driver steering and its rollover and lane-departure limits
(:meth:`~EnvEmergencyStop._run_emergency_stop`, also what
:func:`truckgym.envs.emergency.emergency_stop` calls on an env), the control step continued by
the stop (:meth:`~EnvEmergencyStop._emergency_step`) and the drive to a station before a stop
(:meth:`~EnvEmergencyStop._drive_to`). The manoeuvre itself is :mod:`truckgym.envs.emergency`.
"""

from __future__ import annotations

import dataclasses
import math

from truckgym.envs.step import StepSummary, reduce_substeps


class EnvEmergencyStop:
    """The env's side of the emergency stop (a base of ``TruckEnv``: it reads the env's driver,
    episode parameters, last step summary and sub-step buffer, and runs its ``_simulate``)."""

    def _resolve_stop(self, road) -> float | None:
        """[m] the front-axle station where ``emergency_stop_at`` brakes on ``road`` (None:
        never). ``"bottom"``: one JTG truck stopping sight distance (the road's design speed,
        the descent's mean grade) before the end of the longest descent, so that the stop runs
        on the descent's grade with the brakes as hot as the descent made them; a road without
        a descent has no bottom (never)."""
        at = self._stop_at
        if at != "bottom":
            return at
        d = self._descent
        if d is None:
            return None
        from truckgym.envs.emergency import sight_distance

        sd = sight_distance()
        cls = sd.design_class(self._stop_speed or road.spec.design_speed)
        return max(d["start"], d["end"] - min(sd.distance(cls, d["grade"]), d["end"]))

    def _draw_stop(self, rng) -> None:
        """With ``emergency_stop_probability``: whether this episode runs the emergency stop,
        drawn from ``rng`` (one uniform number, after every other draw of the reset, so that
        without the option no draw changes); an episode without it has no stop station."""
        share = self._stop_share
        if share is not None:
            on = float(rng.random()) < share
            self._stop_station = self._resolve_stop(self.road) if on else None

    def _run_emergency_stop(self, *, design_speed=None, params=None):
        """The emergency stop from the current state with the built-in driver steering
        (:func:`~truckgym.envs.emergency.run_stop`): ``(states, StopResult)``."""
        from truckgym.envs.emergency import run_stop

        drv, ep = self._driver, self._ep
        half = ep.lane_departure_fraction * self._lane_width  # [m]
        lift_limit = ep.rollover_lift_time * self.physics_hz  # [physics steps]
        roll_limit = math.radians(ep.rollover_roll_angle)
        lift = [self._last.lift]

        def steer(s):
            return drv.steer(s), drv.offset

        def check(s, offset):
            lift[0] = lift[0] + 1 if abs(s.ltr) >= 1.0 else 0
            if lift[0] >= lift_limit - 1e-9 or abs(s.roll) >= roll_limit:
                return "rollover"
            if abs(offset) > half:
                return "lane_departure"
            return None

        station = drv.station
        if design_speed is None:
            from truckgym.envs.emergency import sight_distance

            design_speed = sight_distance().design_class(
                self._stop_speed or self.road.spec.design_speed
            )
        return run_stop(
            self.vehicle,
            steer=steer,
            tick=self._k,
            check=check,
            hook=self.on_substep,
            steer0=self._steer,
            offset0=drv.offset,
            station=station,
            design_speed=design_speed,
            params=params,
        )

    def _emergency_step(self, s: StepSummary) -> StepSummary:
        """The control step ``s`` continued by the emergency stop: one summary of both."""
        before = list(self._states[: s.n])
        stop, result = self._run_emergency_stop()
        out = result.as_dict()
        if result.outcome == "numerical":
            return dataclasses.replace(
                s.numerical_end(s.n + len(stop), (s.n + len(stop)) / self.physics_hz),
                emergency_stop=out,
            )
        drv = self._driver
        self._steer = drv.steer_from(
            stop[-1].position, stop[-1].yaw, math.cos(stop[-1].pitch), stop[-1].speed
        )
        merged = reduce_substeps(
            before + stop,
            self._last,
            self.physics_hz,
            station=drv.station,
            offset=drv.offset,
            offset_max=max(s.offset_max, result.max_lane_offset),
            pedal=-1.0,
            retarder=0.0,
        )
        # the body sideslip atan2(v_y, v_x) of a truck creeping to standstill is no stability
        # measure: the stop's counts above the R13 lock-report speed, as in its result
        return dataclasses.replace(
            merged, emergency_stop=out, sideslip=max(s.sideslip, result.max_sideslip)
        )

    def _drive_to(self, station: float) -> None:
        """Drive on at the current speed (the cruise controller, physics-rate driver) until
        the front axle passes ``station`` [m] (for :func:`~truckgym.envs.emergency.emergency_stop`
        called on the env; the episode's metrics are not updated)."""
        if not math.isfinite(station):
            raise ValueError(f"at_station must be a finite station [m], got {station!r}")
        target = max(self._last.state.speed, 1.0)
        n = 0
        while self._last.station < station:
            last = self._last
            s = self._simulate(*self._driver.pedals(target, last.state.speed, last.station), target)
            if s.numerical:
                raise RuntimeError("the drive to the emergency stop left the physics' range")
            self._last = s
            n += 1
            if n * self._n_sub > 3600 * self.physics_hz:
                raise RuntimeError(f"station {station:g} m not reached in an hour")


__all__ = ["EnvEmergencyStop"]
