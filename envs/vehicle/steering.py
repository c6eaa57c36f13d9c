"""Steering: the actuator's rate limit and travel, Ackermann geometry, the knuckle servo.

The driver commands a bicycle road-wheel angle; the hydraulic steering follows it at most at
``steer_rate`` and within ``max_steer`` (the steering's own limits, not an input check), and
the two knuckles are held at their Ackermann angles by a stiff PD servo
(``_step.steer_servo``), which also cancels the tires' kingpin moment, as a power-steering
linkage does.
"""

from __future__ import annotations

import math

from truckgym.envs.vehicle import _step


class Steering:
    """Rate-limited bicycle angle to knuckle targets for a ``track`` [m] and ``wheelbase`` [m]
    (front axle to the equivalent rear axle)."""

    def __init__(
        self, max_steer: float, steer_rate: float, track: float, wheelbase: float, dt: float
    ):
        self.max_steer = max_steer  # [rad]
        self._step = steer_rate * dt  # [rad] per physics step
        self._half_track_over_wheelbase = track / (2.0 * wheelbase)
        self.reset()

    def reset(self) -> None:
        self.angle = 0.0  # [rad] bicycle steering angle after the rate limit
        self._ackermann = (0.0, 0.0, 0.0)  # (bicycle angle, left, right) [rad] last computed
        self._held_cmd = None  # a command the angle has reached: the same targets again

    def targets(self, steer_cmd: float) -> tuple[float, float]:
        """Knuckle targets (left, right) [rad] after one step towards ``steer_cmd`` [rad]."""
        if steer_cmd == self._held_cmd:  # reached and held: nothing moves (the driver's tick
            return self._ackermann[1], self._ackermann[2]  # holds a command for 8 steps)
        cmd = float(steer_cmd)
        if not math.isfinite(cmd):
            raise ValueError(f"steer must be finite, got {steer_cmd!r}")
        cmd = min(max(cmd, -self.max_steer), self.max_steer)
        step = self._step
        self.angle += min(max(cmd - self.angle, -step), step)
        delta = self.angle
        if delta == self._ackermann[0]:  # held steering: the same targets
            self._held_cmd = steer_cmd if delta == cmd else None
            return self._ackermann[1], self._ackermann[2]
        if abs(delta) < 1e-9:
            left = right = 0.0
        else:
            # Ackermann: cot(delta_l) = cot(delta) - T/(2W) for a left turn (delta > 0)
            cot = 1.0 / math.tan(delta)
            half = self._half_track_over_wheelbase
            left, right = math.atan(1.0 / (cot - half)), math.atan(1.0 / (cot + half))
        self._ackermann = (delta, left, right)
        self._held_cmd = steer_cmd if delta == cmd else None
        return left, right


def servo_torques(
    q, qd, n_susp: int, left: float, right: float, w_steer, omega_s: float, zeta: float, dt: float
) -> tuple[float, float]:
    """The steering actuator's torques [N m] on the two knuckles, whose joints follow the
    ``n_susp`` suspension joints in ``q``, ``qd`` (``_step.steer_servo``)."""
    n = n_susp
    return (
        _step.steer_servo(q[n], qd[n], left, w_steer[0], omega_s, zeta, dt),
        _step.steer_servo(q[n + 1], qd[n + 1], right, w_steer[1], omega_s, zeta, dt),
    )


__all__ = ["Steering", "servo_torques"]
